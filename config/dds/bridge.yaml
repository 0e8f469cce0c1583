# mcpc bridge configuration (`mcpc bridge --config FILE`); see README.md in this folder.
# Command-line options override these values.

# Cyclone DDS profile, used when CYCLONEDDS_URI is not set (relative to this file).
dds_profile: loopback.xml
domain_id: 0              # -1: the profile's default domain
topic_suffix: ""          # appended to every topic name; tests use it to stay apart
reliability: reliable     # or best_effort; the controller must use the same
receive: listener         # or waitset: take references on the bridge's own waitset thread (README)
status_period_s: 0.1      # rt/mcpc/bridge_status at least this often, and on every event
frame_id: base_link       # of rt/joint_states

watchdog:
  hold_after_missed_periods: 3      # then: last position, zero velocity and feed-forward
  stop_after_s: 0.5                 # then: controlled stop of the hardware
  resume_max_position_error_rad: 0.05  # a reference farther than this from the measured
                                       # position does not restart a stopped robot (about one
                                       # period at the velocity limit: the wrapper's step check)

gains:                    # every joint; the reference's gain_scale multiplies them
  kp: 1000.0              # N·m/rad
  kd: 10.0                # N·m·s/rad

# The in-process stand-in robot (--backend loopback): echoes commands into states.
loopback:
  joints: 30
  period_s: 0.005
  position_min_rad: -3.0
  position_max_rad: 3.0
  velocity_max_rad_s: 10.0
  effort_max_nm: 300.0

# Configuration of the hrp2 backend (hardware layer).
hardware_config: ../hardware/hrp2.yaml

# SCHED_FIFO priority of the servo thread; the DDS receive thread runs one below, the sender
# threads two below. 0 keeps the default scheduler. Needs CAP_SYS_NICE (refusal is logged).
realtime_priority: 0

# CPUs the whole bridge process (servo, DDS and sender threads, Cyclone's own) runs on; empty:
# all. On the robot, one isolated CPU (isolcpus) for the bridge is the usual choice (docs/bridge.md).
cpu_affinity: []

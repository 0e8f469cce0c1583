#include "mcpc/hardware/backends.hpp"

#include <cmath>
#include <stdexcept>

#include "mcpc/hardware/can/can_backend.hpp"
#include "mcpc/hardware/can/drive_simulator.hpp"
#include "mcpc/hardware/can/simulated_bus.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#endif

namespace mcpc::hardware {
namespace {

std::string default_config(const std::string& file) {
  return std::string(MCPC_CONFIG_DIR) + "/hardware/" + file;
}

#if defined(MCPC_HARDWARE_HAS_MOCK)
// The CAN backend whose buses end in simulated drives that move the mock robot. Owns the whole
// chain; the drives run on their own thread, as real drives would on the far side of the bus.
class SimulatedCanBackend final : public HardwareBackend {
 public:
  explicit SimulatedCanBackend(const mock::MockOptions& options)
      : robot_(std::make_unique<mock::MujocoRobot>(options)),
        plant_(*robot_, options.noise, options.crane ? options.crane_release_after_s : -1.0) {
    can::SimulatedBus bus =
        can::make_simulated_bus(robot_->servo_map(), &plant_, robot_->half_sitting());
    simulator_ = std::move(bus.drives);
    can_ = std::move(bus.backend);
  }
  ~SimulatedCanBackend() override { simulator_->stop(); }

  std::string_view name() const override { return "hrp2-sim"; }
  const std::vector<std::string>& joint_names() const override { return can_->joint_names(); }
  const std::vector<JointLimits>& limits() const override { return can_->limits(); }
  double period_s() const override { return can_->period_s(); }
  void configure() override {
    can_->configure();
    // The drives are the far side of the bus: not on the servo thread's CPU, when there is another.
    // A CPU that cannot be had leaves the simulator unpinned, which only costs speed.
    static_cast<void>(simulator_->start(0, rt::another_cpu(robot_->servo_map().servo_cpu)));
  }
  Result power(bool on) override { return can_->power(on); }
  Result servo(bool on) override { return can_->servo(on); }
  Result read(JointState& state) override { return can_->read(state); }
  Result write(const JointCommand& command, const std::vector<PdGains>& gains) override {
    return can_->write(command, gains);
  }
  Result controlled_stop() override { return can_->controlled_stop(); }
  std::uint32_t alarms() const override { return can_->alarms(); }
  void clear_alarms() override { can_->clear_alarms(); }
  Result wait_for_period() override { return can_->wait_for_period(); }
  std::int64_t last_deadline_ns() const override { return can_->last_deadline_ns(); }
  std::int64_t last_wake_ns() const override { return can_->last_wake_ns(); }
  // The sensors come over the CAN bus from the simulated sensor nodes (config/hardware/hrp2.yaml
  // `sensors:`), fed by the mock's physics on the drives' thread.
  const SensorLayout* sensors() const override { return can_->sensors(); }
  Result read_sensors(SensorState& state) override { return can_->read_sensors(state); }
  bool ready_for_motion() const override { return plant_.crane_gone(); }
  Result push_base(const std::array<double, 3>& force_world_n, double duration_s) override {
    if (!std::isfinite(force_world_n[0]) || !std::isfinite(force_world_n[1]) ||
        !(duration_s > 0.0)) {
      return Result::invalid_command;
    }
    plant_.request_push(force_world_n, duration_s);
    return Result::ok;
  }
  bool fallen() const override { return plant_.fallen(); }
  void set_active_contacts(std::uint32_t mask) override { plant_.set_active_contacts(mask); }

 private:
  std::unique_ptr<mock::MujocoRobot> robot_;
  mock::MujocoPlant plant_;
  std::unique_ptr<can::DriveSimulator> simulator_;
  std::unique_ptr<can::CanBackend> can_;
};
#endif

}  // namespace

std::vector<std::string> backend_names() {
#if defined(MCPC_HARDWARE_HAS_MOCK)
  return {"hrp2", "hrp2-sim", "mock"};
#else
  return {"hrp2"};
#endif
}

BackendSetup make_backend(const std::string& name, const std::string& config_path,
                          const World* world) {
  BackendSetup setup;
  if (name == "hrp2") {
    if (world != nullptr && (!world->obstacles.empty() || !world->contacts.empty())) {
      throw std::runtime_error("hardware backend hrp2: a simulated world (" + world->source +
                               ") cannot be given to the real robot");
    }
    setup.robot_yaml = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml";
    can::CanConfig config =
        can::load_can_config(config_path.empty() ? default_config("hrp2.yaml") : config_path);
    setup.safety = config.safety;
    setup.gains = config.joint_gains();
    setup.servo_cpu = config.servo_cpu;
    setup.backend = can::CanBackend::open(std::move(config));
    return setup;
  }
#if defined(MCPC_HARDWARE_HAS_MOCK)
  if (name == "mock" || name == "hrp2-sim") {
    mock::MockOptions options =
        mock::load_mock_options(config_path.empty() ? default_config("mock.yaml") : config_path);
    const can::CanConfig map = can::load_can_config(options.servo_map);
    setup.safety = map.safety;
    setup.gains = map.joint_gains();
    setup.servo_cpu = map.servo_cpu;
    setup.robot_yaml = options.robot_yaml;
    if (world != nullptr) options.world = *world;
    if (name == "mock") {
      options.realtime = true;
      setup.backend = std::make_unique<mock::MockBackend>(options);
    } else {
      setup.backend = std::make_unique<SimulatedCanBackend>(options);
    }
    return setup;
  }
#endif
  std::string known;
  for (const auto& n : backend_names()) known += " " + n;
  throw std::runtime_error("unknown hardware backend '" + name + "' (known:" + known + ")");
}

std::unique_ptr<HardwareInterface> make_interface(const std::string& name,
                                                  const std::string& config_path) {
  BackendSetup setup = make_backend(name, config_path);
  auto iface = std::make_unique<HardwareInterface>(std::move(setup.backend), setup.safety);
  iface->set_gains(setup.gains);
  iface->configure();
  return iface;
}

}  // namespace mcpc::hardware

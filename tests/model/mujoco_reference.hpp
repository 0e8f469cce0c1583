// MuJoCo (libmujoco-dev) as the independent reference of the dynamics tests: the URDF is turned
// into MJCF straight from urdfdom's tree and MuJoCo's mj_inverse gives the generalised forces.
#pragma once

#include <mujoco/mujoco.h>

#include <unistd.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "mcpc/model/data.hpp"
#include "mcpc/model/mjcf.hpp"
#include "mcpc/model/model.hpp"

namespace mcpc::test {

class MujocoReference {
 public:
  MujocoReference(const std::string& urdf_xml, const mcpc::model::Model& model) : model_(model) {
    mcpc::model::MjcfOptions options;
    options.floating_base = model.floating_base;
    options.constraints = false;
    options.contacts = false;
    options.collision_geoms = false;
    const std::string mjcf = mcpc::model::urdf_string_to_mjcf(urdf_xml, "test", options);
    const auto path =
        std::filesystem::temp_directory_path() /
        ("mcpc_mujoco_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".xml");
    std::ofstream(path) << mjcf;
    char error[1000] = "";
    m_ = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    std::filesystem::remove(path);
    if (m_ == nullptr) throw std::runtime_error(std::string("MuJoCo: ") + error + "\n" + mjcf);
    d_ = mj_makeData(m_);
    for (int j = 0; j < model.joint_count(); ++j) {
      const int id = mj_name2id(m_, mjOBJ_JOINT, model.bodies[j + 1].joint_name.c_str());
      if (id < 0) throw std::runtime_error("MuJoCo has no joint " + model.bodies[j + 1].joint_name);
      qpos_address_.push_back(m_->jnt_qposadr[id]);
      dof_address_.push_back(m_->jnt_dofadr[id]);
    }
  }
  ~MujocoReference() {
    mj_deleteData(d_);
    mj_deleteModel(m_);
  }
  MujocoReference(const MujocoReference&) = delete;
  MujocoReference& operator=(const MujocoReference&) = delete;

  // Generalised forces in mcpc's convention: [f_world(3), m_world(3) about the base origin,
  // tau(n)] with a floating base, tau(n) without.
  Eigen::VectorXd inverse_dynamics(const mcpc::model::BaseState& base, const Eigen::VectorXd& q,
                                   const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq) {
    mj_resetData(m_, d_);
    const int n = model_.joint_count();
    if (model_.floating_base) {
      // MuJoCo's free joint: position and unit quaternion (w x y z); velocity = linear velocity of
      // the body origin (world) and angular velocity in the body frame; the same for qacc;
      // generalised force = force (world) and moment about the origin (body frame).
      const Eigen::Quaterniond quat(base.R);
      const Eigen::Vector3d w_body = base.R.transpose() * base.w;
      const Eigen::Vector3d dw_body = base.R.transpose() * base.dw;
      for (int k = 0; k < 3; ++k) {
        d_->qpos[k] = base.p(k);
        d_->qvel[k] = base.v(k);
        d_->qvel[3 + k] = w_body(k);
        d_->qacc[k] = base.a(k);
        d_->qacc[3 + k] = dw_body(k);
      }
      d_->qpos[3] = quat.w();
      d_->qpos[4] = quat.x();
      d_->qpos[5] = quat.y();
      d_->qpos[6] = quat.z();
    }
    for (int j = 0; j < n; ++j) {
      d_->qpos[qpos_address_[j]] = q(j);
      d_->qvel[dof_address_[j]] = dq(j);
      d_->qacc[dof_address_[j]] = ddq(j);
    }
    mj_inverse(m_, d_);
    Eigen::VectorXd out(model_.velocity_dimension());
    int row = 0;
    if (model_.floating_base) {
      const Eigen::Vector3d m_body(d_->qfrc_inverse[3], d_->qfrc_inverse[4], d_->qfrc_inverse[5]);
      out.head<3>() =
          Eigen::Vector3d(d_->qfrc_inverse[0], d_->qfrc_inverse[1], d_->qfrc_inverse[2]);
      out.segment<3>(3) = base.R * m_body;
      row = 6;
    }
    for (int j = 0; j < n; ++j) out(row + j) = d_->qfrc_inverse[dof_address_[j]];
    return out;
  }

 private:
  const mcpc::model::Model& model_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::vector<int> qpos_address_, dof_address_;
  static inline int counter_ = 0;
};

}  // namespace mcpc::test

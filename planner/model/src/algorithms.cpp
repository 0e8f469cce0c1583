// Explicit instantiations of the templated algorithms for double.
#include "mcpc/model/algorithms.hpp"

namespace mcpc::model {
template void forward_kinematics<double>(const Model&, Data&, const BaseState&,
                                         const ConstVectorRef<double>&);
template void frame_jacobian<double>(const Model&, const Data&, int, Eigen::MatrixXd&);
template void rnea<double>(const Model&, Data&, const BaseState&, const ConstVectorRef<double>&,
                           const ConstVectorRef<double>&, const ConstVectorRef<double>&,
                           std::span<const PointForce>);
template bool distribute_contact_forces<double>(std::span<const ContactPoint>,
                                                const Eigen::Vector3d&, const Eigen::Vector3d&,
                                                const Eigen::Vector3d&, std::span<Eigen::Vector3d>);
}  // namespace mcpc::model

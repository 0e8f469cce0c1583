#include "mcpc/planner/interval_dynamics.hpp"

#include "mcpc/taylor/taylor.hpp"

namespace mcpc::planner {

template class IntervalDynamicsTpl<double>;
template class IntervalDynamicsTpl<taylor::Taylor<double, 5>>;

}  // namespace mcpc::planner

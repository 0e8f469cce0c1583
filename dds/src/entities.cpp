#include "mcpc/dds/entities.hpp"

namespace mcpc::dds {

DdsError::DdsError(std::string_view operation, dds_return_t code)
    : std::runtime_error(std::string(operation) + " failed: " + dds_strretcode(code)),
      code_(code) {}

dds_return_t check(dds_return_t result, std::string_view operation) {
  if (result < 0) throw DdsError(operation, result);
  return result;
}

void Entity::reset() noexcept {
  // Deleting an entity whose parent was deleted first returns an error; nothing to do then.
  if (handle_ > 0) static_cast<void>(dds_delete(handle_));
  handle_ = 0;
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);
}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}

Listener::Listener(void* arg) : listener_(dds_create_listener(arg)) {
  if (listener_ == nullptr) throw DdsError("dds_create_listener", DDS_RETCODE_OUT_OF_RESOURCES);
}
Listener::~Listener() {
  if (listener_ != nullptr) dds_delete_listener(listener_);
}

std::string_view to_string(Reliability reliability) {
  return reliability == Reliability::reliable ? "reliable" : "best_effort";
}

Reliability parse_reliability(std::string_view text) {
  if (text == "reliable") return Reliability::reliable;
  if (text == "best_effort" || text == "best-effort") return Reliability::best_effort;
  throw std::invalid_argument("reliability must be 'reliable' or 'best_effort', not '" +
                              std::string(text) + "'");
}

Qos control_qos(Reliability reliability) {
  Qos qos;
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  if (reliability == Reliability::reliable) {
    // With KEEP_LAST(1) a write replaces an unacknowledged sample instead of blocking; the
    // blocking time only bounds waits on resource limits.
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  } else {
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  return qos;
}

std::string_view qos_policy_name(std::int32_t policy_id) {
  switch (policy_id) {
    case DDS_DURABILITY_QOS_POLICY_ID:
      return "durability";
    case DDS_DEADLINE_QOS_POLICY_ID:
      return "deadline";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID:
      return "latency_budget";
    case DDS_OWNERSHIP_QOS_POLICY_ID:
      return "ownership";
    case DDS_LIVELINESS_QOS_POLICY_ID:
      return "liveliness";
    case DDS_RELIABILITY_QOS_POLICY_ID:
      return "reliability";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID:
      return "destination_order";
    case DDS_PRESENTATION_QOS_POLICY_ID:
      return "presentation";
    case DDS_PARTITION_QOS_POLICY_ID:
      return "partition";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID:
      return "data_representation";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID:
      return "type_consistency";
    default:
      return "other";
  }
}

Participant::Participant(dds_domainid_t domain_id)
    : Entity(check(dds_create_participant(domain_id, nullptr, nullptr), "dds_create_participant")) {
}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor,
             const std::string& name, const Qos& qos)
    : Entity(
          check(dds_create_topic(participant.get(), &descriptor, name.c_str(), qos.get(), nullptr),
                "dds_create_topic " + name)) {}

Writer::Writer(const Participant& participant, const Topic& topic, const Qos& qos,
               const Listener* listener)
    : Entity(check(dds_create_writer(participant.get(), topic.get(), qos.get(),
                                     listener != nullptr ? listener->get() : nullptr),
                   "dds_create_writer")) {}

Reader::Reader(const Participant& participant, const Topic& topic, const Qos& qos,
               const Listener* listener)
    : Entity(check(dds_create_reader(participant.get(), topic.get(), qos.get(),
                                     listener != nullptr ? listener->get() : nullptr),
                   "dds_create_reader")) {}

ReadCondition::ReadCondition(const Reader& reader)
    : Entity(check(dds_create_readcondition(reader.get(), DDS_ANY_STATE),
                   "dds_create_readcondition")) {}

GuardCondition::GuardCondition(const Participant& participant)
    : Entity(check(dds_create_guardcondition(participant.get()), "dds_create_guardcondition")) {}

void GuardCondition::trigger() {
  check(dds_set_guardcondition(get(), true), "dds_set_guardcondition");
}

Waitset::Waitset(const Participant& participant)
    : Entity(check(dds_create_waitset(participant.get()), "dds_create_waitset")) {}

void Waitset::attach(const Entity& condition, dds_attach_t tag) {
  check(dds_waitset_attach(get(), condition.get(), tag), "dds_waitset_attach");
}

dds_return_t Waitset::wait(dds_attach_t* triggered, std::size_t capacity, dds_duration_t timeout) {
  return dds_waitset_wait(get(), triggered, capacity, timeout);
}

}  // namespace mcpc::dds

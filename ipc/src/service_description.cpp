#include "homeward/ipc/service_description.hpp"

namespace homeward::ipc {

iox::capro::ServiceDescription to_service_description(const Topic& topic) {
  return iox::capro::ServiceDescription{
      iox::capro::IdString_t(iox::cxx::TruncateToCapacity, topic.service),
      iox::capro::IdString_t(iox::cxx::TruncateToCapacity, topic.instance),
      iox::capro::IdString_t(iox::cxx::TruncateToCapacity, topic.event)};
}

}  // namespace homeward::ipc

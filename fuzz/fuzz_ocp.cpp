// libFuzzer target: from_msg + check_ocp. The input is a plain XCDR1
// (little-endian, no encapsulation header) liftmpc::msg::OcpDefinition, as a
// peer would send it; a payload fastcdr cannot read is skipped (that layer is
// fuzz_cdr's). Everything that reads is converted (from_msg: enum ranges) and
// validated (check_ocp: every field); a rejection must name a field.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include "liftmpc/dds/convert.hpp"
#include "liftmpc/msg/liftmpc.h"
#include "liftmpc/ocp_validate.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  liftmpc::msg::OcpDefinition m;
  {
    eprosima::fastcdr::FastBuffer buf(reinterpret_cast<char*>(const_cast<uint8_t*>(data)), size);
    eprosima::fastcdr::Cdr cdr(buf, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
    try {
      m.deserialize(cdr);
    } catch (...) {
      return 0;  // not a readable OcpDefinition
    }
  }
  liftmpc::OcpDefinition def;
  std::string enum_errors;
  const bool enums_ok = liftmpc::dds::from_msg(m, def, &enum_errors);
  if (!enums_ok && enum_errors.empty()) {
    std::fprintf(stderr, "from_msg failed without a message\n");
    std::abort();
  }
  const liftmpc::OcpCheck check = liftmpc::check_ocp(def);
  for (const auto& e : check.errors) {
    if (e.field.empty() || e.reason.empty()) {
      std::fprintf(stderr, "check_ocp: an error without field or reason: '%s: %s'\n", e.field.c_str(),
                   e.reason.c_str());
      std::abort();
    }
  }
  if (check.errors.empty() && check.model == nullptr) {
    std::fprintf(stderr, "check_ocp: no model and no error\n");
    std::abort();
  }
  return 0;
}

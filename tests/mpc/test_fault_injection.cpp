// `mcpc run --inject-fault` (app/fault_injection.hpp): the forms it takes, the cycles each one
// breaks, and the refusals. The runs that use it are RunCommand.fault-all-replans and
// RunCommand.fault-recover (run_command.sh).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "fault_injection.hpp"

namespace {

using mcpc::app::FaultInjection;
using mcpc::app::parse_fault;

std::string refusal(const std::string& text) {
  try {
    static_cast<void>(parse_fault(text));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(FaultInjection, NoneByDefault) {
  const FaultInjection f = parse_fault("");
  EXPECT_FALSE(f.active);
  EXPECT_FALSE(f.applies(0.0, 1));
  EXPECT_FALSE(f.applies(1e9, 1000));
}

TEST(FaultInjection, AllReplansBreaksEveryCycle) {
  const FaultInjection f = parse_fault("all-replans");
  EXPECT_TRUE(f.active);
  for (const double t : {-2.0, 0.0, 0.7, 1e6}) EXPECT_TRUE(f.applies(t, 1)) << t;
  EXPECT_TRUE(f.applies(0.0, 12345));
}

TEST(FaultInjection, AMotionTimeRangeIsHalfOpen) {
  const FaultInjection f = parse_fault("unreachable@0.5-1.25");
  EXPECT_TRUE(f.active);
  EXPECT_FALSE(f.by_cycle);
  EXPECT_FALSE(f.applies(0.4999, 1));
  EXPECT_TRUE(f.applies(0.5, 1));
  EXPECT_TRUE(f.applies(1.2499, 7));
  EXPECT_FALSE(f.applies(1.25, 7));
  // The cycle number does not matter for a time range.
  EXPECT_TRUE(f.applies(1.0, 1));
  EXPECT_TRUE(f.applies(1.0, 99));
  EXPECT_TRUE(parse_fault("unreachable@2-3").applies(2.0, 1));
}

TEST(FaultInjection, ACycleRangeIncludesBothEnds) {
  const FaultInjection f = parse_fault("unreachable#2-3");
  EXPECT_TRUE(f.by_cycle);
  EXPECT_FALSE(f.applies(0.0, 1));
  EXPECT_TRUE(f.applies(0.0, 2));
  EXPECT_TRUE(f.applies(5.0, 3));
  EXPECT_FALSE(f.applies(0.1, 4));
  const FaultInjection one = parse_fault("unreachable#1-1");
  EXPECT_TRUE(one.applies(0.0, 1));
  EXPECT_FALSE(one.applies(0.0, 2));
}

TEST(FaultInjection, BadFormsAreRefusedByName) {
  for (const char* bad :
       {"bogus", "unreachable", "unreachable@", "unreachable@1", "unreachable@a-b",
        "unreachable@-1-2", "all-replans ", "unreachable#1-x"}) {
    const std::string why = refusal(bad);
    EXPECT_NE(why.find(std::string("--inject-fault ") + bad), std::string::npos)
        << bad << ": " << why;
    EXPECT_NE(why.find("expected all-replans"), std::string::npos) << bad << ": " << why;
  }
  EXPECT_NE(refusal("unreachable#0-2").find("whole numbers from 1"), std::string::npos);
  EXPECT_NE(refusal("unreachable#1.5-2").find("whole numbers from 1"), std::string::npos);
  EXPECT_NE(refusal("unreachable@0.5-0.2").find("ends before it starts"), std::string::npos);
  EXPECT_NE(refusal("unreachable#3-2").find("ends before it starts"), std::string::npos);
}

}  // namespace

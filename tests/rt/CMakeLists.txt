# Real-time layer: hand-off primitives, latency histogram, CPU lists and pinning.
mcpc_add_test(test_rt
  SOURCES test_rt.cpp
  LIBS mcpc_rt GTest::gtest_main
  TIMEOUT 60)

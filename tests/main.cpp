// sph-tests: GoogleTest main. Backend validation/debug messages are collected by the fixture in
// support.hpp; any message fails the test that produced it.
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

// AMR formats vl3 does not read (Enzo's HDF5 output) are refused by name, whichever file or
// folder of them is given.
#include <gtest/gtest.h>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

// The Enzo sample of ../shared/data/amr is HDF5, which vl3 does not read: each way in is named.
TEST(AmrFormats, EnzoAndHdf5AreRefusedByName) {
  const std::string folder = test::sharedData("amr/enzo_moving7/DD0010");
  test::expectErrorMentioning([&] { test::load(folder); }, {"Enzo output folder", "moving7_0010.hierarchy", ".vthb"});
  test::expectErrorMentioning([&] { test::load(folder + "/moving7_0010.hierarchy"); }, {"Enzo output folder"});
  test::expectErrorMentioning([&] { test::load(folder + "/moving7_0010.cpu0000"); }, {"HDF5 file", "AMReX plotfiles"});
}

}  // namespace
}  // namespace vl3

// The --device rule every backend shares (select_device in core/backend.hpp): an index, a
// case-insensitive name substring or nothing; among matches the best ranked, the earlier listed
// breaking ties; a selector that matches nothing lists the devices.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/backend.hpp"
#include "core/error.hpp"

namespace sph::test {
namespace {

// A machine as a Vulkan loader might list it: software first, the discrete GPU last.
const std::vector<DeviceCandidate> kDevices = {
    {"llvmpipe (LLVM 15.0.6, 256 bits)", 3, "llvmpipe (LLVM 15.0.6, 256 bits) (CPU)"},
    {"Intel(R) UHD Graphics 770", 1, ""},
    {"NVIDIA H100 80GB HBM3", 0, ""},
    {"NVIDIA GeForce RTX 4090", 0, ""},
};

std::string refusal(std::string_view selector) {
  try {
    (void)select_device("Vulkan", kDevices, selector);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "no InvalidInput";
}

TEST(DeviceSelector, EmptyPicksTheBestRankedTheEarlierListedFirst) {
  EXPECT_EQ(select_device("Vulkan", kDevices, ""), 2u);
  EXPECT_EQ(select_device("OpenGL", {{"a", 1, ""}, {"b", 1, ""}}, ""), 0u);
}

TEST(DeviceSelector, AnIndexPicksThatEntryWhateverItsRank) {
  EXPECT_EQ(select_device("Vulkan", kDevices, "0"), 0u);
  EXPECT_EQ(select_device("Vulkan", kDevices, "3"), 3u);
  EXPECT_EQ(select_device("Vulkan", kDevices, "003"), 3u);
}

TEST(DeviceSelector, ANameSubstringIsCaseInsensitiveAndTakesTheBestMatch) {
  EXPECT_EQ(select_device("Vulkan", kDevices, "rtx"), 3u);
  EXPECT_EQ(select_device("Vulkan", kDevices, "nvidia"), 2u);  // two of rank 0: the earlier listed
  EXPECT_EQ(select_device("Vulkan", kDevices, "LLVMPIPE"), 0u);
  // Every name has an "i": the best ranked, the earlier listed of the two NVIDIA GPUs.
  EXPECT_EQ(select_device("Vulkan", kDevices, "i"), 2u);
}

TEST(DeviceSelector, NoMatchListsEveryDevice) {
  const std::string by_name = refusal("no-such-gpu");
  EXPECT_EQ(by_name.rfind("no Vulkan device matches --device 'no-such-gpu' (an index or a name substring); ", 0), 0u)
      << by_name;
  EXPECT_NE(by_name.find("[0] llvmpipe (LLVM 15.0.6, 256 bits) (CPU), [1] Intel(R) UHD Graphics 770, [2] NVIDIA H100 "
                         "80GB HBM3, [3] NVIDIA GeForce RTX 4090"),
            std::string::npos)
      << by_name;
  const std::string by_index = refusal("4");
  EXPECT_EQ(by_index.rfind("no Vulkan device matches --device '4': there is no device with that index", 0), 0u)
      << by_index;
  // A run of digits too long for any integer is an index like any other, not a crash.
  EXPECT_NE(refusal("99999999999999999999999999").find("no device with that index"), std::string::npos);
}

TEST(DeviceSelector, NoDevicesIsUnsupported) {
  EXPECT_THROW((void)select_device("OpenGL", {}, ""), Unsupported);
}

}  // namespace
}  // namespace sph::test

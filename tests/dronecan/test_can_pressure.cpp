// The pressure test's checker (tests/support/can_pressure.hpp), which the TxGuard tests here
// and the VM pressure test (tests/vm/) rely on: it must fail on a lost, cut, repeated,
// swapped, corrupted or reordered transfer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "support/can_pressure.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::test::PressureChecker;
using lqdg::test::pressure_frames;

constexpr std::uint8_t kNode = 10;

TEST(PressureChecker, FailsOnALostReorderedOrCorruptedFrame) {
  auto run = [](auto mutate) {
    std::vector<dc::CanFrame> stream;
    for (std::uint32_t s = 0; s < 4; ++s) {
      for (const auto& f : pressure_frames(s, kNode)) stream.push_back(f);
    }
    mutate(stream);
    PressureChecker c(kNode);
    for (const auto& f : stream) c.frame(f.id, f.data.data(), f.len);
    return c;
  };
  const PressureChecker ok = run([](std::vector<dc::CanFrame>&) {});
  EXPECT_EQ(ok.complete(), std::vector<std::uint32_t>({0, 1, 2, 3}));
  EXPECT_EQ(ok.bad_frames() + ok.orphans() + ok.cut() + ok.out_of_order(), 0U);

  const PressureChecker lost = run([](std::vector<dc::CanFrame>& s) { s.erase(s.begin() + 8); });
  EXPECT_EQ(lost.complete(), std::vector<std::uint32_t>({0, 2, 3}));
  EXPECT_EQ(lost.bad_frames(), 1U);  // frame 3 of transfer 1 where frame 2 was due
  EXPECT_EQ(lost.orphans(), 2U);     // its frames 4 and 5

  const PressureChecker cut = run([](std::vector<dc::CanFrame>& s) {
    s.erase(s.begin() + 9, s.begin() + 12);  // transfer 1 stops after 3 frames (an abort)
  });
  EXPECT_EQ(cut.complete(), std::vector<std::uint32_t>({0, 2, 3}));
  EXPECT_EQ(cut.cut(), 1U);
  EXPECT_EQ(cut.bad_frames() + cut.orphans(), 0U);

  const PressureChecker repeated =
      run([](std::vector<dc::CanFrame>& s) { s.insert(s.begin() + 8, s[7]); });
  EXPECT_EQ(repeated.complete(), std::vector<std::uint32_t>({0, 2, 3}));

  const PressureChecker swapped =
      run([](std::vector<dc::CanFrame>& s) { std::swap(s[7], s[8]); });
  EXPECT_EQ(swapped.complete(), std::vector<std::uint32_t>({0, 2, 3}));

  const PressureChecker corrupt = run([](std::vector<dc::CanFrame>& s) { s[15].data[2] ^= 1U; });
  EXPECT_EQ(corrupt.complete(), std::vector<std::uint32_t>({0, 1, 3}));

  const PressureChecker reordered = run([](std::vector<dc::CanFrame>& s) {
    std::rotate(s.begin(), s.begin() + 6, s.begin() + 12);  // transfer 1 before 0
  });
  EXPECT_EQ(reordered.out_of_order(), 1U);
}

}  // namespace

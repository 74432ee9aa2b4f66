// Stability case 8 (scale): a 16384^2 image (2^28 pixels, 4 GiB of float RGBA) through
// every compositor in-process, and the wire format's 2^32-byte message.
#include <gtest/gtest.h>

#include <mutex>

#include "../../compositors/common/regions.hpp"
#include "compositing_fixtures.hpp"
#include "test_support.hpp"
#include "vl3/comm/in_process.hpp"

namespace vl3 {
namespace {

constexpr int kSide = 16384;

// Mostly transparent, so that compressed exchanges stay small, with pixels where index
// arithmetic breaks first: the corners, the rows either side of every split of up to
// 2 ranks, the last column and a diagonal. Each value differs so misplacement shows.
Image sparseFrame() {
  Image image(kSide, kSide);
  auto mark = [&](int x, int y) {
    const std::size_t i = static_cast<std::size_t>(y) * kSide + static_cast<std::size_t>(x);
    const float a = 0.25f + 0.5f * static_cast<float>((i * 2654435761u) % 1000u) / 1000.0f;
    image.at(x, y) = Rgba(a * 0.9f, a * 0.5f, a * 0.1f, a);
  };
  for (int x = 0; x < kSide; ++x)
    for (int y : {0, kSide / 2 - 1, kSide / 2, kSide - 1}) mark(x, y);
  for (int y = 0; y < kSide; ++y) {
    mark(kSide - 1, y);
    mark(y, y);
  }
  return image;
}

// The largest difference between `result` and the frame over itself, pixel by pixel.
double worstAgainstSelfOver(const Image& frame, const Image& result) {
  double worst = 0.0;
  const auto& in = frame.pixels();
  const auto& out = result.pixels();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Rgba expected = over(in[i], in[i]);
    for (int c = 0; c < 4; ++c) worst = std::max(worst, static_cast<double>(std::abs(out[i][c] - expected[c])));
  }
  return worst;
}

// Naive: byte counts as int (pixels x 16 overflow past 2^27 pixels), 32-bit message
// lengths (wrap at 4 GiB), row offsets as int products; each lands pixels elsewhere.
// Two ranks share one const partial image (memory: one frame, not two), so the
// composite must equal the frame over itself everywhere.
TEST(LargeImage, EveryCompositorAt16384Squared) {
  const Image frame = sparseFrame();
  for (const std::string& name : test::compiledCompositors()) {
    Image result;
    std::mutex mutex;
    runInProcess(2, [&](Communicator& comm) {
      auto compositor = builtinRegistries().compositors.create(name, "compositor");
      CompositeOptions options;
      options.compress = true;
      StageTimer timer;
      Image mine;
      compositor->composite(comm, frame, {0, 1}, options, mine, timer);
      std::lock_guard lock(mutex);
      if (comm.rank() == 0) result = std::move(mine);
    });
    ASSERT_EQ(result.width(), kSide) << name;
    ASSERT_EQ(result.height(), kSide) << name;
    EXPECT_LE(worstAgainstSelfOver(frame, result), 1e-6) << name;
  }
}

// An uncompressed full frame is 2^32 + 36 bytes: past 32-bit byte counts.
TEST(LargeImage, UncompressedFrameMessageRoundTrips) {
  const Image frame = sparseFrame();
  Image decoded(kSide, kSide);
  const Rows all{0, kSide};
  runInProcess(2, [&](Communicator& comm) {
    if (comm.rank() == 1) {
      compositing::Outgoing outgoing;
      const compositing::Held held{all, frame.pixels().data(), frame.active()};
      StageTimer timer;
      compositing::sendPiece(comm, 0, 1, held, all, kSide, {}, outgoing, timer);
      return;
    }
    Message message;
    const compositing::Piece piece = compositing::receivePiece(comm, 1, 1, all, frame.active(), kSide, message);
    ASSERT_GT(message.size(), std::size_t{1} << 32);
    StageTimer timer;
    compositing::blendPieces({piece}, all, all, kSide, decoded.pixels().data(), {}, timer);
  });
  EXPECT_EQ(std::memcmp(decoded.pixels().data(), frame.pixels().data(), frame.pixelCount() * sizeof(Rgba)), 0);
}

}  // namespace
}  // namespace vl3

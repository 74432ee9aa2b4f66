// Every compositor x 1..8 ranks (in-process threads) x several cameras equals the
// single-rank render; wrong orders are caught; compression changes bytes, not pixels.
#include <gtest/gtest.h>

#include <algorithm>

#include "compositing_fixtures.hpp"
#include "vl3/model/model.hpp"

namespace vl3 {
namespace {

using test::compositeInProcess;
using test::kCompositingSide;
using test::Outcome;
using test::Partials;
using test::renderPartials;
using test::singleRankRender;

class EveryCompositor : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryCompositor, EqualsTheSingleRankRender) {
  for (const auto& [cameraName, camera] : test::compositingCameras()) {
    const Image whole = singleRankRender(camera);
    for (int ranks = 1; ranks <= 8; ++ranks) {
      const Partials partials = renderPartials(ranks, camera);
      const Outcome outcome = compositeInProcess(GetParam(), partials);
      EXPECT_LE(test::compareImages(whole, outcome.image).maxAbsFloat, 1e-5) << cameraName << ", " << ranks << " ranks";
    }
  }
}

TEST_P(EveryCompositor, AWrongOrderIsCaught) {
  const Camera camera = orbitCamera(test::compositingVolume().geometry(), 30, 20, 1.0);
  const Image whole = singleRankRender(camera);
  Partials partials = renderPartials(4, camera);
  std::swap(partials.order[0], partials.order[1]);
  EXPECT_GT(test::compareImages(whole, compositeInProcess(GetParam(), partials).image).maxAbsFloat, 1e-3);
}

// A sparse scene: a far camera leaves most of the image empty.
Partials sparsePartials() {
  Camera camera = orbitCamera(test::compositingVolume().geometry(), 50, 30, 1.0);
  camera.fovYDegrees = 90.0;
  return renderPartials(6, camera);
}

Partials withWholeImagesActive(Partials partials) {
  for (Image& image : partials.images) image.setActive({0, 0, image.width(), image.height()});
  return partials;
}

TEST_P(EveryCompositor, ActiveRectanglesSendOnlyTheirPixelsAndKeepTheImage) {
  const Partials partials = sparsePartials();
  const Outcome whole = compositeInProcess(GetParam(), withWholeImagesActive(partials));
  const Outcome active = compositeInProcess(GetParam(), partials);
  EXPECT_EQ(test::compareImages(whole.image, active.image).maxAbsFloat, 0.0);
  EXPECT_LT(active.bytesSent, 0.5 * whole.bytesSent) << whole.bytesSent << " vs " << active.bytesSent;
}

TEST_P(EveryCompositor, CompressionKeepsPixelsAndSendsFewerBytes) {
  const Partials partials = withWholeImagesActive(sparsePartials());
  const Outcome plain = compositeInProcess(GetParam(), partials);
  CompositeOptions compressed;
  compressed.compress = true;
  for (WireFormat wire : {WireFormat::Float32, WireFormat::Half}) {
    compressed.wire = wire;
    CompositeOptions raw;
    raw.wire = wire;
    const Outcome packed = compositeInProcess(GetParam(), partials, compressed);
    EXPECT_EQ(test::compareImages(compositeInProcess(GetParam(), partials, raw).image, packed.image).maxAbsFloat, 0.0);
    EXPECT_LT(packed.bytesSent, 0.6 * plain.bytesSent) << plain.bytesSent << " vs " << packed.bytesSent;
    // The counters the model reads the compression ratio from: every body's bytes (each message
    // a 36-byte header and runs), against the same active pixels raw.
    const auto counter = [&](const char* name) {
      const auto it = packed.counters.find(name);
      return it == packed.counters.end() ? 0.0 : it->second;
    };
    EXPECT_EQ(counter("runs_bytes") + 36 * packed.messagesSent, packed.bytesSent) << wireFormatName(wire);
    EXPECT_EQ(counter("runs_raw_bytes"), counter("pixels_sent") * static_cast<double>(wireBytesPerPixel(wire)));
    EXPECT_LT(counter("runs_bytes"), 0.6 * counter("runs_raw_bytes"));
  }
  EXPECT_EQ(plain.counters.count("runs_bytes"), 0u);  // raw pieces count no runs
}

// Half and rgba8 partials: within one rounding bound per encoding a pixel can go through, of the
// float32 single-rank image, and not equal to it (the format was used).
TEST_P(EveryCompositor, EveryWireFormatStaysWithinItsBound) {
  // A compositor that declares no exchange shape (the relay example) encodes a pixel at most
  // once per rank (none at one rank): that many stages and values.
  const ExchangeShape* shape = findExchange(builtinRegistries().exchanges, GetParam());
  const auto cameras = test::compositingCameras();
  for (const auto& [cameraName, camera] : {cameras[0], cameras[3]}) {
    const Image whole = singleRankRender(camera);
    for (int ranks = 1; ranks <= 8; ++ranks) {
      const Partials partials = renderPartials(ranks, camera);
      for (WireFormat wire : {WireFormat::Half, WireFormat::Byte}) {
        CompositeOptions options;
        options.wire = wire;
        const double error =
            test::compareImages(whole, compositeInProcess(GetParam(), partials, options).image).maxAbsFloat;
        const WireEncodings encodings = shape       ? wireEncodings(*shape, ranks, true)
                                        : ranks > 1 ? WireEncodings{ranks, ranks}
                                                    : WireEncodings{};
        EXPECT_LE(error, wireErrorBound(wire, encodings) + 1e-5)
            << wireFormatName(wire) << ", " << cameraName << ", " << ranks << " ranks, " << encodings.stages
            << " stages, " << encodings.edges << " edges";
        if (encodings.edges > 0) {
          EXPECT_GT(error, 1e-5) << wireFormatName(wire) << ", " << ranks << " ranks: the format was not used";
        }
      }
    }
  }
}

// Four ranks of which three rendered nothing (a zero-opacity block, one behind the camera): only
// the one rank's pixels travel, at most once per encoding, and the image is that rank's.
TEST_P(EveryCompositor, RanksWithEmptyFootprintsSendNothing) {
  Partials partials;
  const int side = kCompositingSide, rows = 6;
  for (int r = 0; r < 4; ++r) {
    Image image(side, side);
    image.setActive({});
    if (r == 2) {
      for (int y = 0; y < rows; ++y)
        for (int x = 0; x < side; ++x) image.at(x, y) = Rgba(0.2f, 0.1f, 0.05f, 0.4f);
      image.setActive({0, 0, side, rows});
    }
    partials.images.push_back(std::move(image));
    partials.order.push_back(3 - r);
  }
  const Outcome outcome = compositeInProcess(GetParam(), partials);
  EXPECT_EQ(test::compareImages(partials.images[2], outcome.image).maxAbsFloat, 0.0);
  const double message = 36 + rows * side * 16.0;  // header and the rectangle, float32
  EXPECT_LE(outcome.bytesSent, 3 * message) << outcome.bytesSent;
  for (int r : {0, 1, 3}) {
    if (GetParam() == "serial-direct-send") {
      EXPECT_EQ(outcome.bytesSentByRank[static_cast<std::size_t>(r)], 0.0) << "rank " << r;
    }
  }
}

// The model's plan of what each rank receives (active-pixels) is what the compositor sends: per
// rank, the planned pixels at 16 bytes, plus at most one 36-byte header per message.
TEST_P(EveryCompositor, TheModelPlansTheBytesEachRankReceives) {
  if (!model::modelsCompositor(GetParam())) {  // one that declares no exchange shape (the relay example)
    model::Problem p;
    p.activeRects = {{0, 0, 1, 1}};
    p.width = p.height = 1;
    test::expectErrorMentioning([&] { model::plannedTraffic(p, GetParam()); }, {"no model", GetParam()});
    return;
  }
  std::vector<std::pair<std::string, Partials>> cases;
  for (const auto& [cameraName, camera] : test::compositingCameras())
    for (int ranks = 1; ranks <= 8; ++ranks)
      cases.emplace_back(cameraName + ", " + std::to_string(ranks) + " ranks", renderPartials(ranks, camera));
  cases.emplace_back("sparse, 6 ranks", sparsePartials());
  for (const auto& [name, partials] : cases)
    for (const bool inPlace : {false, true}) {  // in place: only what is not read where it lies
      model::Problem p;
      p.N = static_cast<int>(partials.images.size());
      p.width = p.height = kCompositingSide;
      p.order = partials.order;
      p.inPlace = inPlace;
      for (const Image& image : partials.images) p.activeRects.push_back(image.active());
      const model::PlannedTraffic planned = model::plannedTraffic(p, GetParam());
      const Outcome outcome =
          inPlace ? test::compositeInPlace(GetParam(), partials) : compositeInProcess(GetParam(), partials);
      for (int r = 0; r < p.N; ++r) {
        const auto rank = static_cast<std::size_t>(r);
        double pixels = planned.fold[rank] + (r == 0 ? planned.gather : 0.0);
        for (const auto& round : planned.rounds) pixels += round[rank];
        const double headers = outcome.bytesReceivedByRank[rank] - 16 * pixels;
        EXPECT_GE(headers, 0.0) << name << (inPlace ? " in place" : "") << ", rank " << r;
        EXPECT_LE(headers, 36.0 * (2 * p.N + static_cast<double>(planned.rounds.size()) * p.N))
            << name << (inPlace ? " in place" : "") << ", rank " << r;
      }
      if (inPlace && p.N > 1 && GetParam() != "serial-direct-send") {  // rank 0 copies the others' final rows
        EXPECT_GT(planned.inPlaceGather, 0.0) << name;
      }
    }
}

// A block that covers a corner of the image: its rank sends that rectangle and nothing else.
TEST(SerialDirectSend, ACornerBlockSendsOnlyItsRectangle) {
  Partials partials;
  for (int r = 0; r < 2; ++r) {
    Image image(kCompositingSide, kCompositingSide);
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x) image.at(x, y) = Rgba(0.1f * (r + 1), 0.0f, 0.0f, 0.3f);
    image.setActive({0, 0, 12, 12});
    partials.images.push_back(std::move(image));
    partials.order.push_back(r);
  }
  const Outcome outcome = compositeInProcess("serial-direct-send", partials);
  EXPECT_EQ(outcome.bytesSentByRank[1], 36 + 12 * 12 * 16.0);
  Image expected = partials.images[0];
  blendUnder(expected, partials.images[1]);
  EXPECT_EQ(test::compareImages(expected, outcome.image).maxAbsFloat, 0.0);
}

// Partial images whose every row differs (its colour holds the row, the column and the rank), so
// a share placed at the wrong rows cannot match the gathered image.
Partials markedRowPartials(int ranks) {
  Partials partials;
  const float alpha = 0.3f, side = static_cast<float>(kCompositingSide);
  for (int r = 0; r < ranks; ++r) {
    Image image(kCompositingSide, kCompositingSide);
    for (int y = 0; y < kCompositingSide; ++y)
      for (int x = 0; x < kCompositingSide; ++x)
        image.at(x, y) =
            alpha * Rgba((static_cast<float>(y) + 1) / (side + 1), (static_cast<float>(x) + 1) / (side + 1),
                         static_cast<float>(r + 1) / static_cast<float>(ranks + 1), 1.0f);
    partials.images.push_back(std::move(image));
    partials.order.push_back(ranks - 1 - r);  // front to back: the last rank nearest
  }
  return partials;
}

TEST_P(EveryCompositor, SharesCoverTheFrameOnceAndEqualTheGatheredImage) {
  for (int ranks = 1; ranks <= 8; ++ranks)
    for (const bool inPlace : {false, true}) {
      const Partials partials = markedRowPartials(ranks);
      const Image gathered = compositeInProcess(GetParam(), partials).image;
      const auto shares = test::sharesInProcess(GetParam(), partials, inPlace);
      std::vector<int> holders(kCompositingSide, 0);
      for (const auto& share : shares) {
        ASSERT_EQ(share.width, kCompositingSide);
        ASSERT_EQ(share.pixels.size(), static_cast<std::size_t>(share.rowCount) * kCompositingSide);
        for (int y = share.firstRow; y < share.firstRow + share.rowCount; ++y) {
          ++holders[static_cast<std::size_t>(y)];
          for (int x = 0; x < kCompositingSide; ++x)
            ASSERT_EQ(share.pixels[static_cast<std::size_t>(y - share.firstRow) * kCompositingSide + x],
                      gathered.at(x, y))
                << ranks << " ranks" << (inPlace ? " in place" : "") << ", row " << y << ", column " << x;
        }
      }
      for (int y = 0; y < kCompositingSide; ++y)
        EXPECT_EQ(holders[static_cast<std::size_t>(y)], 1) << ranks << " ranks: row " << y << " held this many times";
    }
}

// Frames wide enough that a blend takes them a few rows at a time, and runs pieces resume
// where the last band stopped: partials with transparent spans of every length, which every
// row, column and rank colours differently, in a shuffled order.
Partials wideSpottedPartials(int ranks) {
  constexpr int kWidth = 4096, kHeight = 13;
  Partials partials;
  for (int r = 0; r < ranks; ++r) {
    Image image(kWidth, kHeight);
    const PixelRect active{97 * r, r, kWidth - 31 * r, kHeight - (r % 2)};
    for (int y = active.y0; y < active.y1; ++y)
      for (int x = active.x0; x < active.x1; ++x)
        if ((x / (r + 3) + y) % 4 != 0)
          image.at(x, y) = 0.5f * Rgba(static_cast<float>(x % 61) / 61.0f, static_cast<float>(y + 1) / kHeight,
                                       static_cast<float>(r + 1) / static_cast<float>(ranks), 1.0f);
    image.setActive(active);
    partials.images.push_back(std::move(image));
    partials.order.push_back((r * 2 + 1) % ranks);
  }
  return partials;
}

// Every layer blended front to back, pixel by pixel: the blend's values, how ever it walks them.
Image blendedInOrder(const Partials& partials) {
  Image out = partials.images[static_cast<std::size_t>(partials.order[0])];
  for (std::size_t i = 1; i < partials.order.size(); ++i)
    blendUnder(out, partials.images[static_cast<std::size_t>(partials.order[i])]);
  return out;
}

TEST_P(EveryCompositor, WideFramesBlendAsEveryPixelInOrder) {
  for (const int ranks : {3, 5}) {
    const Partials partials = wideSpottedPartials(ranks);
    const Image expected = blendedInOrder(partials);
    const Outcome raw = compositeInProcess(GetParam(), partials);
    EXPECT_LE(test::compareImages(expected, raw.image).maxAbsFloat, 1e-6) << ranks << " ranks";
    CompositeOptions runs;
    runs.compress = true;
    EXPECT_EQ(test::compareImages(raw.image, compositeInProcess(GetParam(), partials, runs).image).maxAbsFloat, 0.0)
        << ranks << " ranks, runs";
    EXPECT_EQ(test::compareImages(raw.image, test::compositeInPlace(GetParam(), partials).image).maxAbsFloat, 0.0)
        << ranks << " ranks, in place";
  }
}

// Ranks of one node read each other's partials where they lie: the image is the one messages
// give, bit for bit in float32, and what is read in place is not sent. Direct-send, serial
// direct-send and a single swap round send no pixels at all; later swap rounds, and a fold's
// fronts, still send theirs.
TEST_P(EveryCompositor, InPlaceGivesTheImageMessagesGive) {
  std::vector<std::pair<std::string, Partials>> cases;
  for (const auto& [cameraName, camera] : test::compositingCameras())
    for (int ranks = 1; ranks <= 8; ++ranks)
      cases.emplace_back(cameraName + ", " + std::to_string(ranks) + " ranks", renderPartials(ranks, camera));
  cases.emplace_back("sparse, 6 ranks", sparsePartials());
  const ExchangeShape* shape = findExchange(builtinRegistries().exchanges, GetParam());
  for (const auto& [name, partials] : cases) {
    const Outcome messages = compositeInProcess(GetParam(), partials);
    const Outcome inPlace = test::compositeInPlace(GetParam(), partials);
    EXPECT_EQ(test::compareImages(messages.image, inPlace.image).maxAbsFloat, 0.0) << name;
    const auto ranks = partials.images.size();
    if (!shape) {  // a compositor that does not read in place (the relay example) sends as before
      EXPECT_EQ(inPlace.bytesSent, messages.bytesSent) << name;
      continue;
    }
    if (shape->kind != ExchangeShape::Kind::SwapRounds || ranks <= 2) {
      EXPECT_EQ(inPlace.bytesSent, 0.0) << name;
    } else {
      EXPECT_LT(inPlace.bytesSent, messages.bytesSent) << name;
    }
    if (ranks > 1 && messages.bytesSent > 0) {
      EXPECT_GT(inPlace.counters.count("pixels_in_place"), 0u) << name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Compositors, EveryCompositor, ::testing::ValuesIn(test::compiledCompositors()),
                         [](const auto& test) {
                           std::string name = test.param;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace vl3

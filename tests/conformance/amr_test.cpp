// AMR hierarchies on every backend: levels placed exactly (a linear field is reproduced), the
// finest covering level wins, renders match the field sampled densely at the finest level.
#include "vl3/loaders/amr.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

namespace vl3 {
namespace {

using Field = std::function<double(const glm::dvec3& world)>;

// A 2-level-0-box, 2-level-1-box, 1-level-2-box layout on an odd-sized domain of unit coarse
// cells from (0.5, -1, 2): the level-1 boxes abut at x, the level-2 box overlaps both.
AmrHierarchy layout(int levels) {
  AmrHierarchy h;
  h.domainLo = {0.5, -1.0, 2.0};
  h.coarseCellSize = {1.0, 1.0, 1.0};
  h.coarseCells = {8, 6, 7};
  h.where = "test hierarchy";
  h.levels.resize(static_cast<std::size_t>(levels));
  h.levels[0].boxes = {{{0, 0, 0}, {3, 5, 6}, {}}, {{4, 0, 0}, {7, 5, 6}, {}}};
  if (levels > 1) {
    h.levels[1].ratio = Index3(2);
    h.levels[1].boxes = {{{2, 1, 2}, {9, 9, 11}, {}}, {{10, 1, 2}, {13, 9, 11}, {}}};
  }
  if (levels > 2) {
    h.levels[2].ratio = Index3(2);
    h.levels[2].boxes = {{{8, 6, 8}, {23, 15, 19}, {}}};
  }
  return h;
}

// Fills every box with the field at its cell centres (level l's value when `perLevel`).
AmrHierarchy filled(AmrHierarchy h, const Field& field) {
  for (std::size_t l = 0; l < h.levels.size(); ++l) {
    const glm::dvec3 size = h.coarseCellSize / glm::dvec3(h.domainCells(l) / h.coarseCells);
    for (AmrBox& box : h.levels[l].boxes) {
      const Index3 cells = box.cells();
      box.values.clear();
      for (std::int64_t z = 0; z < cells.z; ++z)
        for (std::int64_t y = 0; y < cells.y; ++y)
          for (std::int64_t x = 0; x < cells.x; ++x) {
            const glm::dvec3 centre = h.domainLo + (glm::dvec3(box.lo + Index3(x, y, z)) + 0.5) * size;
            box.values.push_back(static_cast<float>(field(centre)));
          }
    }
  }
  return h;
}

glm::dvec3 worldOf(const Geometry& g, const glm::dvec3& p) { return g.origin + p * g.spacing; }

TEST(AmrField, ReproducesALinearFieldOnEveryLevel) {
  const Field linear = [](const glm::dvec3& w) { return 0.1 + 0.02 * w.x + 0.03 * w.y - 0.01 * w.z; };
  const SparseField field = amrField(filled(layout(3), linear));
  const Geometry& g = field.geometry();
  EXPECT_EQ(g.dims, Index3(32, 24, 28));
  EXPECT_EQ(g.spacing, glm::dvec3(0.25));
  EXPECT_EQ(g.origin, glm::dvec3(0.625, -0.875, 2.125));  // the finest cells' centres
  // Away from the domain's edge (where coarse levels clamp), every level interpolates a
  // linear field exactly, so wherever the sample falls back it must agree.
  int tried = 0;
  for (double z = 2.3; z < 25.5; z += 1.7)
    for (double y = 2.1; y < 21.5; y += 1.3)
      for (double x = 2.2; x < 29.5; x += 0.9, ++tried) {
        const glm::dvec3 p(x, y, z);
        ASSERT_NEAR(field.sample(p), linear(worldOf(g, p)), 2e-6) << x << " " << y << " " << z;
      }
  EXPECT_GT(tried, 3000);
}

TEST(AmrField, TheFinestLevelCoveringAPointWins) {
  const AmrHierarchy h = layout(3);
  AmrHierarchy levels = h;
  for (std::size_t l = 0; l < levels.levels.size(); ++l)
    for (AmrBox& box : levels.levels[l].boxes)
      box.values.assign(static_cast<std::size_t>(box.cells().x * box.cells().y * box.cells().z),
                        static_cast<float>(l + 1));
  const SparseField field = amrField(levels);
  EXPECT_EQ(field.levels().size(), 3u);
  EXPECT_EQ(field.sample(glm::dvec3(15.3, 10.2, 13.7)), 3.0);  // inside the level-2 box
  EXPECT_EQ(field.sample(glm::dvec3(23.5, 10.2, 13.7)), 2.0);  // past its last cell centre: level 1
  EXPECT_EQ(field.sample(glm::dvec3(19.5, 5.0, 12.0)), 2.0);   // across the two level-1 boxes' seam
  EXPECT_EQ(field.sample(glm::dvec3(2.0, 2.0, 2.0)), 1.0);     // no fine box: level 0
  EXPECT_EQ(field.sample(glm::dvec3(15.5, 20.0, 13.0)), 1.0);  // between the two level-0 boxes too
  // The densified lattice takes each point from its finest level.
  const Volume dense = densify(field);
  EXPECT_EQ(dense.value(16, 10, 14), 3.0);
  EXPECT_EQ(dense.value(26, 10, 14), 2.0);
  EXPECT_EQ(dense.value(1, 1, 1), 1.0);
}

TEST(AmrField, BoxesOutsideTheirLevelOrShortOfValuesAreRefused) {
  AmrHierarchy h = filled(layout(2), [](const glm::dvec3&) { return 0.0; });
  h.levels[1].boxes[1].hi.x = 16;  // the level-1 domain is 16 cells wide
  test::expectErrorMentioning([&] { amrField(h); }, {"test hierarchy", "level 1", "outside the level's domain"});
  h = filled(layout(2), [](const glm::dvec3&) { return 0.0; });
  h.levels[1].boxes[0].values.pop_back();
  test::expectErrorMentioning([&] { amrField(h); }, {"level 1", "values for"});
}

TEST(AmrField, ARegionKeepsOnlyTheBoxesItsSamplesReach) {
  const AmrHierarchy h = layout(3);
  // The level-2 box spans global x 8..23; a region ending at x 4 cannot read it.
  EXPECT_FALSE(amrBoxReaches(h, 2, {8, 6, 8}, {23, 15, 19}, {0, 0, 0}, {4, 23, 27}));
  EXPECT_TRUE(amrBoxReaches(h, 2, {8, 6, 8}, {23, 15, 19}, {0, 0, 0}, {6, 23, 27}));
  // A level-1 box's cells 2..9 are centred at global 4.5..18.5: reachable from x 20 with the stencil.
  EXPECT_TRUE(amrBoxReaches(h, 1, {2, 2, 3}, {9, 7, 10}, {20, 0, 0}, {31, 23, 27}));
  EXPECT_FALSE(amrBoxReaches(h, 1, {2, 2, 3}, {9, 7, 10}, {23, 0, 0}, {31, 23, 27}));
}

// Features as an AMR code would refine them (world units): a sharp blob inside the level-2
// box, a wider one inside level 1, and a broad one the coarsest level resolves.
double blobs(const glm::dvec3& w) {
  double v = 0.0;
  for (const auto& [centre, radius, height] :
       {std::tuple{glm::dvec3(4.5, 1.75, 5.5), 0.8, 0.7}, std::tuple{glm::dvec3(4.5, 1.75, 5.5), 1.6, 0.4},
        std::tuple{glm::dvec3(2.0, 3.0, 7.0), 12.0, 0.3}}) {
    const double r = glm::length(w - centre) / radius;
    v += height * std::exp(-2.0 * r * r);
  }
  return std::min(v, 1.0);
}

// The three-level hierarchy, or (`refined` false) the same domain with its fine levels empty.
Volume amrVolume(bool refined) {
  AmrHierarchy h = filled(layout(3), blobs);
  if (!refined)
    for (std::size_t l = 1; l < h.levels.size(); ++l) h.levels[l].boxes.clear();
  auto field = std::make_shared<SparseField>(amrField(h));
  const Geometry g = field->geometry();
  return Volume(g, field, Index3(0));
}

// The field sampled at every finest cell centre: what the hierarchy approximates.
Volume denseFinest() {
  const Geometry g = amrGeometry(layout(3));
  Volume dense(g, VoxelType::Float32);
  for (std::int64_t z = 0; z < g.dims.z; ++z)
    for (std::int64_t y = 0; y < g.dims.y; ++y)
      for (std::int64_t x = 0; x < g.dims.x; ++x) dense.setValue(x, y, z, blobs(worldOf(g, glm::dvec3(x, y, z))));
  return dense;
}

TransferFunction amrTf() {
  return TransferFunction({{0.0, {0.1, 0.3, 1.0}}, {1.0, {1.0, 0.6, 0.1}}},
                          {{0.0, 0.0}, {0.1, 0.0}, {0.35, 0.02}, {1.0, 0.6}}, std::nullopt);
}

class AmrBackends : public ::testing::TestWithParam<std::string> {};

// Stated tolerance (docs/sparse.md): within 0.03 per channel and 55 dB PSNR of the dense
// finest render, and closer to it than the same domain with its fine levels left empty.
TEST_P(AmrBackends, RendersAsTheFieldSampledAtTheFinestLevel) {
  const std::string backend = GetParam();
  const Volume amr = amrVolume(true), coarse = amrVolume(false), dense = denseFinest();
  const TransferFunction tf = amrTf();
  for (const auto& [cameraName, camera] : test::standardCameras(dense.geometry())) {
    const Image expected = test::renderVolume(backend, dense, camera, tf, 64, 56, 0.8, 1, 1.0);
    ASSERT_TRUE(test::showsSomething(expected, 20)) << cameraName;
    const Image image = test::renderVolume(backend, amr, camera, tf, 64, 56, 0.8, 1, 1.0);
    const auto amrError = test::compareImages(expected, image);
    const auto coarseError =
        test::compareImages(expected, test::renderVolume(backend, coarse, camera, tf, 64, 56, 0.8, 1, 1.0));
    EXPECT_LE(amrError.maxAbsFloat, 0.03) << cameraName;
    EXPECT_GE(amrError.psnr, 55.0) << cameraName;
    EXPECT_LT(amrError.maxAbsFloat, coarseError.maxAbsFloat) << cameraName;
    EXPECT_GT(amrError.psnr, coarseError.psnr) << cameraName;
    // Blocks of the hierarchy share its levels and blend to the whole.
    const Image split = test::renderVolume(backend, amr, camera, tf, 64, 56, 0.8, 3, 1.0);
    EXPECT_LE(test::compareImages(image, split).maxAbsFloat, 1e-5) << cameraName << ", 3 blocks";
    // Blocks as MPI ranks hold them, each with its own window of every level.
    const Image windowed = test::renderWindowedBlocks(backend, amr, camera, tf, 64, 56, 0.8, 3);
    EXPECT_LE(test::compareImages(image, windowed).maxAbsFloat, 1e-5) << cameraName << ", 3 windowed blocks";
    if (backend != "reference") {  // the float backends against the double reference, on the same levels
      const Image reference = test::renderVolume("reference", amr, camera, tf, 64, 56, 0.8, 1, 1.0);
      EXPECT_EQ(test::budgetViolation(test::compareImages(reference, image), {}), "") << cameraName;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, AmrBackends, ::testing::ValuesIn(test::availableBackends()),
                         [](const auto& test) { return test.param; });

}  // namespace
}  // namespace vl3

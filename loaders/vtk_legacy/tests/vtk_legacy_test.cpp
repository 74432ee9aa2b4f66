// Legacy VTK: the real files of ../shared/data/vtk against their README facts and a second
// read of the same bytes, and written fixtures for every header form the loader accepts.
#include <gtest/gtest.h>

#include <sstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

using test::load;

TEST(VtkLegacy, IronProteinBinaryWithAspectRatioAndBlankLines) {
  const std::string path = test::sharedData("vtk/ironProt.vtk");
  const Volume v = load(path);
  EXPECT_EQ(v.dims(), Index3(68, 68, 68));
  EXPECT_EQ(v.type(), VoxelType::UInt8);
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(1.0));
  EXPECT_EQ(v.geometry().origin, glm::dvec3(0.0));
  const ValueRange r = computeRange(v);
  EXPECT_EQ(r.min, 0);
  EXPECT_EQ(r.max, 255);
  // Second path: the payload is the file's last 314,432 bytes before its one trailing newline.
  LoadOptions raw;
  raw.loader = "raw";
  raw.dims = Index3(68, 68, 68);
  raw.type = VoxelType::UInt8;
  const std::string payload = test::readWhole(path).substr(fileSize(path) - 314432 - 1, 314432);
  const std::string copy = test::temporaryPath("iron_payload.raw");
  test::writeFile(copy, payload);
  const Volume second = load(copy, raw);
  test::expectSameVolume(v, second);
  test::expectSameRender(v, second);
}

TEST(VtkLegacy, MatrixAsciiFlatImage) {
  const Volume v = load(test::sharedData("vtk/matrix.vtk"));
  EXPECT_EQ(v.dims(), Index3(10, 5, 2));  // one slice, read as a slab one spacing thick
  EXPECT_EQ(v.type(), VoxelType::Float32);
  const ValueRange r = computeRange(v);
  EXPECT_EQ(r.min, 0);
  EXPECT_EQ(r.max, 1);
  // Second path: the same values written as a BINARY (big-endian) legacy file.
  const std::vector<double> all = test::allValues(v), firstPlane(all.begin(), all.begin() + 50);
  std::ostringstream binary;
  binary << "# vtk DataFile Version 3.0\nmatrix again\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 10 5 1\n"
         << "SPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 50\nSCALARS values float\nLOOKUP_TABLE default\n"
         << test::packed<float>(firstPlane, true) << "\n";
  const std::string copy = test::temporaryPath("matrix_binary.vtk");
  test::writeFile(copy, binary.str());
  test::expectSameVolume(v, load(copy));
  test::expectSameRender(v, load(copy));
}

// A header with everything a writer may put around the scalars.
std::string richAsciiFile(const std::vector<double>& values, const Index3& d) {
  std::ostringstream text;
  text << "# vtk DataFile Version 2.0\nrich fixture\nASCII\n\n# a comment in the header\n"
       << "DATASET STRUCTURED_POINTS\nDIMENSIONS " << d.x << " " << d.y << " " << d.z << "\n\n"
       << "SPACING 0.5 2 3\nORIGIN -1 4 7\n";
  text << "POINT_DATA " << values.size() << "\n";
  text << "SCALARS density double 1\nLOOKUP_TABLE mytable\n";
  for (double v : values) text << v << "\n";
  text << "LOOKUP_TABLE mytable 2\n0 0 0 1\n1 1 1 1\n";
  text << "VECTORS flow float\n";
  for (double v : values) text << v << " " << 2 * v << " " << -v << "\n";
  text << "FIELD extras 1\nweights 2 " << values.size() << " int\n";
  for (double v : values) text << v << " " << v + 1 << "\n";
  return text.str();
}

TEST(VtkLegacy, AsciiHeaderFormsArraysAndComponents) {
  const Index3 d(5, 4, 3);
  const auto values = test::fixtureValues(d);
  const std::string path = test::temporaryPath("rich.vtk");
  test::writeFile(path, richAsciiFile(values, d));
  const Volume density = load(path);
  EXPECT_EQ(density.type(), VoxelType::Float64);
  EXPECT_EQ(density.geometry().spacing, glm::dvec3(0.5, 2, 3));
  EXPECT_EQ(density.geometry().origin, glm::dvec3(-1, 4, 7));
  EXPECT_EQ(test::allValues(density), values);

  LoadOptions flow;
  flow.array = "flow";
  flow.component = std::string(1, 'y');  // not = "y": GCC 12 warns falsely (-Wrestrict) on that
  const auto y = test::allValues(load(path, flow));
  for (std::size_t i = 0; i < values.size(); ++i) ASSERT_EQ(y[i], 2 * values[i]);
  flow.component = "magnitude";
  const auto magnitude = test::allValues(load(path, flow));
  for (std::size_t i = 0; i < values.size(); ++i) ASSERT_NEAR(magnitude[i], std::sqrt(6.0) * values[i], 1e-4);
  flow.component = "3";
  test::expectErrorMentioning([&] { load(path, flow); }, {"rich.vtk", "flow", "3 component(s)"});
  LoadOptions missing;
  missing.array = "pressure";
  test::expectErrorMentioning([&] { load(path, missing); }, {"rich.vtk", "pressure", "density, flow"});
}

TEST(VtkLegacy, CellDataSitsAtCellCentres) {
  const Index3 cells(3, 2, 2);  // of a 4 x 3 x 3 point grid
  const auto values = test::fixtureValues(cells);
  std::ostringstream text;
  text << "# vtk DataFile Version 3.0\ncells\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 3\n"
       << "SPACING 2 2 2\nORIGIN 0 0 0\nCELL_DATA 12\nSCALARS c short\nLOOKUP_TABLE default\n"
       << test::packed<std::int16_t>(values, true) << "\n";
  const std::string path = test::temporaryPath("cells.vtk");
  test::writeFile(path, text.str());
  const Volume v = load(path);
  EXPECT_EQ(v.dims(), cells);
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_EQ(v.geometry().origin, glm::dvec3(1, 1, 1));
  EXPECT_EQ(test::allValues(v), values);
}

TEST(VtkLegacy, OtherDatasetsAreRefusedByName) {
  const std::string path = test::temporaryPath("grid.vtk");
  test::writeFile(path, "# vtk DataFile Version 3.0\ng\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 2 2 2\n");
  test::expectErrorMentioning([&] { load(path); }, {"grid.vtk", "RECTILINEAR_GRID", "STRUCTURED_POINTS"});
}

}  // namespace
}  // namespace vl3

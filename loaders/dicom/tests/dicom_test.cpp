// DICOM: the real pydicom slices against their tags and their raw pixel bytes, and series
// written here with DCMTK: sorted by position (not file name), rescaled, both byte orders,
// and every inconsistency refused by name.
#include <dcmtk/config/osconfig.h>
// osconfig.h must come first.
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "loader_fixtures.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

using test::load;
namespace fs = std::filesystem;

TEST(Dicom, CtSmallSignedRescaledSlice) {
  const std::string path = test::sharedData("dicom/pydicom/CT_small.dcm");
  const Volume v = load(path);
  EXPECT_EQ(v.dims(), Index3(128, 128, 2));  // one slice, read as a slab one spacing thick
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_NEAR(v.geometry().spacing.x, 0.661468, 1e-6);
  EXPECT_NEAR(v.geometry().spacing.y, 0.661468, 1e-6);
  EXPECT_NEAR(v.geometry().origin.x, -158.135803, 1e-6);
  EXPECT_NEAR(v.geometry().origin.y, -179.035797, 1e-6);
  EXPECT_NEAR(v.geometry().origin.z + 0.5 * v.geometry().spacing.z, -75.699997, 1e-6);  // the slice, mid-slab
  // Second path: the uncompressed pixel data (int16 LE), the 32,768 bytes before the file's
  // 12-byte trailing-padding element header and its 126 bytes; the loader adds RescaleIntercept -1024.
  const std::string pixels = test::temporaryPath("ct_small_pixels.raw");
  test::writeFile(pixels, test::readWhole(path).substr(fileSize(path) - 126 - 12 - 32768, 32768));
  LoadOptions raw;
  raw.loader = "raw";
  raw.dims = Index3(128, 128, 1);
  raw.type = VoxelType::Int16;
  raw.endian = Endian::Little;
  const Volume stored = load(pixels, raw);
  for (std::int64_t y = 0; y < 128; ++y)
    for (std::int64_t x = 0; x < 128; ++x) ASSERT_EQ(v.value(x, y, 0), stored.value(x, y, 0) - 1024);
  EXPECT_EQ(computeRange(stored).min, 128);
  EXPECT_EQ(computeRange(stored).max, 2191);
  Volume rescaled(v.geometry(), VoxelType::Int16);  // both planes of the slab
  for (std::int64_t z = 0; z < 2; ++z)
    for (std::int64_t y = 0; y < 128; ++y)
      for (std::int64_t x = 0; x < 128; ++x) rescaled.setValue(x, y, z, stored.value(x, y, 0) - 1024);
  test::expectSameRender(v, rescaled);
}

TEST(Dicom, MrSmallSlice) {
  const Volume v = load(test::sharedData("dicom/pydicom/MR_small.dcm"));
  EXPECT_EQ(v.dims(), Index3(64, 64, 2));  // one slice, read as a slab one spacing thick
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_NEAR(v.geometry().spacing.x, 0.3125, 1e-9);
  EXPECT_EQ(computeRange(v).min, 127);
  EXPECT_EQ(computeRange(v).max, 2145);
}

TEST(Dicom, FolderWithTwoSeriesAsksWhichOne) {
  test::expectErrorMentioning([] { load(test::sharedData("dicom/pydicom")); },
                              {"pydicom", "2 series", "--array", "1.3.6.1.4.1.5962.1.3.1.1.20040119072730.12322"});
  LoadOptions ct;
  ct.array = "1.3.6.1.4.1.5962.1.3.1.1.20040119072730.12322";
  EXPECT_EQ(load(test::sharedData("dicom/pydicom"), ct).dims(), Index3(128, 128, 2));
}

struct SliceSpec {
  double z;  // position along the normal
  int columns = 6;
  int rows = 5;
  double slope = 1, intercept = 0;
  std::string series = "1.2.826.0.1.3680043.2.1125.777";
};

// The stored value of pixel (x, y) of slice k, signed so the sign handling is exercised.
std::int16_t storedPixel(int x, int y, int k) { return static_cast<std::int16_t>(40 * x - 25 * y + 100 * k - 90); }

void writeSlice(const std::string& file, const SliceSpec& spec, int k, bool bigEndian) {
  DcmFileFormat format;
  DcmDataset* ds = format.getDataset();
  char uid[100];
  ds->putAndInsertString(DCM_SOPClassUID, UID_CTImageStorage);
  ds->putAndInsertString(DCM_SOPInstanceUID, dcmGenerateUniqueIdentifier(uid, SITE_INSTANCE_UID_ROOT));
  ds->putAndInsertString(DCM_SeriesInstanceUID, spec.series.c_str());
  ds->putAndInsertString(DCM_Modality, "CT");
  ds->putAndInsertUint16(DCM_Rows, static_cast<Uint16>(spec.rows));
  ds->putAndInsertUint16(DCM_Columns, static_cast<Uint16>(spec.columns));
  ds->putAndInsertUint16(DCM_SamplesPerPixel, 1);
  ds->putAndInsertString(DCM_PhotometricInterpretation, "MONOCHROME2");
  ds->putAndInsertUint16(DCM_BitsAllocated, 16);
  ds->putAndInsertUint16(DCM_BitsStored, 16);
  ds->putAndInsertUint16(DCM_HighBit, 15);
  ds->putAndInsertUint16(DCM_PixelRepresentation, 1);
  // A tilted series: rows along (0,1,0), columns along (0,0,1), so the normal is +x.
  ds->putAndInsertString(DCM_ImageOrientationPatient, "0\\1\\0\\0\\0\\1");
  ds->putAndInsertString(DCM_ImagePositionPatient, (std::to_string(spec.z) + "\\3\\-4").c_str());
  ds->putAndInsertString(DCM_PixelSpacing, "0.5\\0.75");  // between rows, between columns
  std::ostringstream slope, intercept;
  slope << spec.slope;
  intercept << spec.intercept;
  ds->putAndInsertString(DCM_RescaleSlope, slope.str().c_str());
  ds->putAndInsertString(DCM_RescaleIntercept, intercept.str().c_str());
  std::vector<Uint16> pixels;
  for (int y = 0; y < spec.rows; ++y)
    for (int x = 0; x < spec.columns; ++x) pixels.push_back(static_cast<Uint16>(storedPixel(x, y, k)));
  ds->putAndInsertUint16Array(DCM_PixelData, pixels.data(), static_cast<unsigned long>(pixels.size()));
  const OFCondition status =
      format.saveFile(file.c_str(), bigEndian ? EXS_BigEndianExplicit : EXS_LittleEndianExplicit);
  ASSERT_TRUE(status.good()) << file << ": " << status.text();
}

// Slices written in a fresh folder, named so that file-name order is not position order.
std::string writeSeries(const std::string& name, const std::vector<SliceSpec>& slices, bool bigEndian = false) {
  const std::string folder = test::temporaryPath(name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  for (std::size_t k = 0; k < slices.size(); ++k)
    writeSlice(folder + "/IM" + std::to_string(slices.size() - k) + ".dcm", slices[k], static_cast<int>(k), bigEndian);
  test::writeFile(folder + "/README.txt", "not a DICOM file");
  return folder;
}

std::vector<SliceSpec> evenSeries(double slope = 1, double intercept = 0) {
  std::vector<SliceSpec> slices;
  for (double z : {7.5, 10.0, 2.5, 5.0}) {  // written out of order
    SliceSpec s;
    s.z = z;
    s.slope = slope;
    s.intercept = intercept;
    slices.push_back(s);
  }
  return slices;
}

// Slice index k was written at position z_k; sorted, position order is 2.5, 5, 7.5, 10.
int writtenIndexAt(int sorted) {
  static const int order[4] = {2, 3, 0, 1};
  return order[sorted];
}

TEST(Dicom, SeriesSortedByPositionWithSpacingFromPositions) {
  for (bool bigEndian : {false, true}) {
    const Volume v = load(writeSeries(bigEndian ? "series_be" : "series_le", evenSeries(), bigEndian));
    ASSERT_EQ(v.dims(), Index3(6, 5, 4));
    EXPECT_EQ(v.type(), VoxelType::Int16);
    EXPECT_DOUBLE_EQ(v.geometry().spacing.z, 2.5);
    EXPECT_DOUBLE_EQ(v.geometry().spacing.x, 0.75);  // between columns
    EXPECT_DOUBLE_EQ(v.geometry().spacing.y, 0.5);   // between rows
    // The image frame: origin along row (y), column (z) and normal (x) of the first slice.
    EXPECT_DOUBLE_EQ(v.geometry().origin.x, 3.0);
    EXPECT_DOUBLE_EQ(v.geometry().origin.y, -4.0);
    EXPECT_DOUBLE_EQ(v.geometry().origin.z, 2.5);
    for (int k = 0; k < 4; ++k)
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 6; ++x)
          ASSERT_EQ(v.value(x, y, k), storedPixel(x, y, writtenIndexAt(k)))
              << (bigEndian ? "big" : "little") << " endian";
  }
}

TEST(Dicom, RescaleKeepsIntegersWhenTheyFitElseFloat) {
  const Volume integral = load(writeSeries("series_rescale_int", evenSeries(2, -1000)));
  EXPECT_EQ(integral.type(), VoxelType::Int16);
  EXPECT_EQ(integral.value(1, 2, 0), 2 * storedPixel(1, 2, writtenIndexAt(0)) - 1000);
  const Volume fractional = load(writeSeries("series_rescale_float", evenSeries(0.5, 0.25)));
  EXPECT_EQ(fractional.type(), VoxelType::Float32);
  EXPECT_DOUBLE_EQ(fractional.value(3, 1, 2), 0.5 * storedPixel(3, 1, writtenIndexAt(2)) + 0.25);
}

TEST(Dicom, InconsistentSeriesAreRefused) {
  auto mixed = evenSeries();
  mixed[1].columns = 7;
  test::expectErrorMentioning([&] { load(writeSeries("series_mixed", mixed)); },
                              {"inconsistent series", "7 x 5", "6 x 5"});
  auto duplicated = evenSeries();
  duplicated[1].z = duplicated[0].z;
  test::expectErrorMentioning([&] { load(writeSeries("series_dup", duplicated)); },
                              {"inconsistent series", "same position", "duplicated"});
  auto uneven = evenSeries();
  uneven[0].z = 8.5;
  test::expectErrorMentioning([&] { load(writeSeries("series_uneven", uneven)); },
                              {"inconsistent series", "slice spacing varies"});
  auto twoSeries = evenSeries();
  twoSeries[3].series = "1.2.3.4";
  test::expectErrorMentioning([&] { load(writeSeries("series_two", twoSeries)); }, {"2 series", "1.2.3.4: 1 slice(s)"});
}

TEST(Dicom, AListOfFilesIsASeries) {
  const std::string folder = writeSeries("series_list", evenSeries());
  const std::string list = "dicom:" + folder + "/IM1.dcm," + folder + "/IM3.dcm";
  const Volume v = load(list);
  EXPECT_EQ(v.dims(), Index3(6, 5, 2));
  EXPECT_DOUBLE_EQ(v.geometry().spacing.z, 5.0);
}

}  // namespace
}  // namespace vl3

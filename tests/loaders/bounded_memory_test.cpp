// Bounded memory: a loader holds the volume and at most one compressed block or read chunk,
// never a second copy of the data. Checked by the peak resident size of `vl3 info` on a
// 128 MiB volume, against the volume itself (a naive reader needs twice as much).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sstream>

#include "loader_fixtures.hpp"

namespace vl3 {
namespace {

constexpr int kSide = 320;  // 320^3 float32 = 125 MiB
constexpr double kVolumeBytes = 4.0 * kSide * kSide * kSide;

std::vector<double> bigValues() {
  std::vector<double> values(static_cast<std::size_t>(kSide) * kSide * kSide);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<double>(i % 1000) * 0.25;
  return values;
}

// Peak resident bytes of one vl3 run, from wait4. The child is forked after this test has
// freed its own copies of the data: a child counts the pages it starts with (and a vforked
// one would count this process's lifetime peak).
double peakBytesOf(const std::vector<std::string>& args) {
  std::vector<std::string> argv{VL3_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> pointers;
  for (auto& arg : argv) pointers.push_back(arg.data());
  pointers.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execv(pointers[0], pointers.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "vl3 " << args.front() << " failed";
  return static_cast<double>(usage.ru_maxrss) * 1024.0;
}

// What loading adds over the program's own footprint (its libraries: Mesa, PoCL, ...).
void expectBounded(const std::string& path) {
  const double baseline = peakBytesOf({"--version"});
  const double peak = peakBytesOf({"info", path, "--bins", "2"});
  std::remove(path.c_str());
  EXPECT_LT(peak - baseline, 1.25 * kVolumeBytes)
      << "loading took " << (peak - baseline) / 1048576 << " MiB for a " << kVolumeBytes / 1048576 << " MiB volume";
  EXPECT_GT(peak - baseline, 0.9 * kVolumeBytes) << "the volume itself must be there";
}

TEST(BoundedMemory, LegacyVtkBinary) {
  const std::string path = test::temporaryPath("big.vtk");
  std::ostringstream header;
  header << "# vtk DataFile Version 3.0\nbig\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS " << kSide << " " << kSide
         << " " << kSide << "\nPOINT_DATA " << kSide * kSide * kSide << "\nSCALARS v float\nLOOKUP_TABLE default\n";
  test::writeFile(path, header.str() + test::packed<float>(bigValues(), true));
  expectBounded(path);
}

TEST(BoundedMemory, VtiAppendedZlibBlocks) {
  if (!test::loaderCompiled("vti")) GTEST_SKIP() << "this build has no vti loader (VL3_LOADER_VTI=OFF)";
  const std::string path = test::temporaryPath("big.vti");
  {
    const std::string data = test::packed<float>(bigValues(), false);
    // VTK's layout: 32 KiB blocks, each compressed on its own.
    const std::size_t block = 32768;
    std::string header, body;
    std::vector<std::string> blocks;
    for (std::size_t i = 0; i < data.size(); i += block) blocks.push_back(test::zlibCompress(data.substr(i, block)));
    header = test::packed<std::uint32_t>({static_cast<double>(blocks.size()), block, 0.0}, false);
    for (const auto& b : blocks)
      header += test::packed<std::uint32_t>({static_cast<double>(b.size())}, false), body += b;
    std::ostringstream xml;
    xml << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        << "header_type=\"UInt32\" compressor=\"vtkZLibDataCompressor\">\n<ImageData WholeExtent=\"0 " << kSide - 1
        << " 0 " << kSide - 1 << " 0 " << kSide - 1 << "\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n<Piece Extent=\"0 "
        << kSide - 1 << " 0 " << kSide - 1 << " 0 " << kSide - 1 << "\">\n<PointData>\n"
        << "<DataArray type=\"Float32\" Name=\"v\" format=\"appended\" offset=\"0\"/>\n</PointData>\n</Piece>\n"
        << "</ImageData>\n<AppendedData encoding=\"raw\">\n_" << header << body << "\n</AppendedData>\n</VTKFile>\n";
    test::writeFile(path, xml.str());
  }  // the test's own copies are freed before vl3 runs
  expectBounded(path);
}

}  // namespace
}  // namespace vl3

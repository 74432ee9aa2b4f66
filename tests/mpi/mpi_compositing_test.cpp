// Under mpiexec: every compositor and wire format over real MPI, each rank rendering its own
// block, with messages and in place: float32 equals the single-rank render within 1e-5 on the
// float image, half and rgba8 within their bounds (checked on rank 0).
#include <gtest/gtest.h>
#include <mpi.h>

#include "compositing_fixtures.hpp"
#include "test_support.hpp"
#include "vl3/comm/mpi_communicator.hpp"
#include "vl3/loaders/synthetic.hpp"
#include "vl3/wire.hpp"

namespace vl3 {
namespace {

MpiCommunicator& world() {
  static MpiCommunicator comm;
  return comm;
}

TEST(MpiCompositing, EveryCompositorEqualsTheSingleRankRender) {
  Volume volume = makeSyntheticVolume("marschner-lobb", {37, 31, 29}, VoxelType::Float32);
  volume.geometry().spacing = {1.0, 1.1, 0.9};
  const TransferFunction tf({{0.0, {0.1, 0.2, 0.9}}, {1.0, {0.9, 0.3, 0.1}}}, {{0.0, 0.0}, {1.0, 0.6}}, std::nullopt);
  MpiCommunicator& comm = world();
  const Decomposition decomposition(volume.dims(), comm.size());
  StageTimer timer;
  auto renderer = builtinRegistries().backends.create(test::fastestBackend(), "backend");
  renderer->setVolume(extractBlock(volume, decomposition, comm.rank()), timer);
  // The ranks of one node share memory (an MPI-3 window): each partial is also read in place.
  std::string whyNot;
  const auto shared = SharedPartials::make(comm, 48, 48, whyNot);
  ASSERT_TRUE(shared) << whyNot;
  int checked = 0;
  for (const auto& [cameraName, camera] : test::standardCameras(volume.geometry()))
    for (const bool inPlace : {false, true}) {
      Image own(48, 48);
      Image& partial = inPlace ? shared->partial() : own;
      renderer->render(camera, RenderParams{&tf, 0.7, 1.0}, partial, timer);
      const auto order = decomposition.visibilityOrder(camera, volume.geometry());
      for (const std::string& name : test::compiledCompositors()) {
        const ExchangeShape* shape = findExchange(builtinRegistries().exchanges, name);
        for (WireFormat wire : {WireFormat::Float32, WireFormat::Half, WireFormat::Byte})
          for (bool compress : {false, true}) {
            CompositeOptions options;
            options.compress = compress;
            options.wire = wire;
            if (inPlace) options.inPlace = shared->inPlace();
            Image result(48, 48);
            builtinRegistries()
                .compositors.create(name, "compositor")
                ->composite(comm, partial, order, options, result, timer);
            if (comm.rank() != 0) {
              continue;
            }
            const Image whole = test::renderVolume(test::fastestBackend(), volume, camera, tf, 48, 48, 0.7, 1, 1.0);
            // float32 as one rank's image; half and rgba8 within their bound for this exchange.
            const double bound = shape ? wireErrorBound(wire, wireEncodings(*shape, comm.size(), true)) : 0.0;
            EXPECT_LE(test::compareImages(whole, result).maxAbsFloat, bound + 1e-5)
                << name << " " << wireFormatName(wire) << (compress ? " (compressed)" : "")
                << (inPlace ? " in place" : "") << ", " << cameraName << ", " << comm.size() << " ranks";
            ++checked;
          }
      }
    }
  if (comm.rank() == 0) {
    EXPECT_EQ(checked, 6 * 2 * static_cast<int>(test::compiledCompositors().size()) * 3 * 2);
  }
}

}  // namespace
}  // namespace vl3

int main(int argc, char** argv) {
  vl3::MpiSession session(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (vl3::world().rank() != 0) {  // one report, from rank 0
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int anyFailed = 0;
  MPI_Allreduce(&failed, &anyFailed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return anyFailed;
}

// Image regions (row ranges) as compositors exchange them: split, encode for the
// wire (raw, or with transparent spans run-length encoded), decode and blend.
#pragma once
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/compositor.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"

namespace vl3::compositing {

struct Rows {
  int begin = 0;
  int end = 0;  // exclusive
  int count() const { return end - begin; }
};

// Piece `index` of `rows` split into `pieces` near-equal parts (some may be empty).
Rows splitRows(const Rows& rows, int pieces, int index);

// Pixels of `rows` of an image `width` wide, starting at `pixels` (row `rows.begin`).
Message encodeRows(const Rgba* pixels, int width, const Rows& rows, bool compress);
// Decodes a message from encodeRows; throws vl3::Error on a malformed message.
std::vector<Rgba> decodeRows(const Message& message, int width, Rows& rows);
// Decodes straight into the rows of a `width` x `height` frame that the message names.
void decodeRowsIntoFrame(const Message& message, int width, int height, Rgba* frame);

// Blends pieces front to back: pieces[0] is nearest the camera. All have equal size.
// The options' blend engine, or core's over on the CPU.
BlendEngine& blendEngineOf(const CompositeOptions& options);
// pieces[0] in front, written to `out` (which may be pieces[0]); the engine records
// the blend stages.
void blendInOrder(const std::vector<PixelSpan>& pieces, int width, Rgba* out, const CompositeOptions& options,
                  StageTimer& timer);
PixelSpan spanOf(const std::vector<Rgba>& pixels);

// Gives `result` the frame's size unless it has it already (rank 0's result image).
void sizeFrame(Image& result, int width, int height);

// Sends each rank's final region to rank 0, which writes it into `result`.
// `mine` are this rank's pixels of `rows` in a `width` x `height` frame.
void gatherToRoot(Communicator& comm, const std::vector<Rgba>& mine, const Rows& rows, int width, int height,
                  bool holdsRegion, bool compress, Image& result, StageTimer& timer);

inline constexpr int kGatherTag = 900;

}  // namespace vl3::compositing

// Image regions as compositors exchange them: rows of the frame, of which only an active
// rectangle travels, in a wire format (float32, half, rgba8), raw or with transparent runs
// skipped; pieces are read in place from the messages and blended there (docs/distributed.md).
#pragma once
#include <vector>

#include "vl3/communicator.hpp"
#include "vl3/compositor.hpp"
#include "vl3/exchange_plan.hpp"
#include "vl3/image.hpp"
#include "vl3/timing.hpp"
#include "vl3/wire.hpp"

namespace vl3::compositing {

// Rows, splitRows and rowsRect are vl3/exchange_plan.hpp's, shared with the model.

// Rows of the frame as one rank holds them: every pixel valid, transparent outside `active`.
struct Held {
  Rows rows;
  const Rgba* pixels = nullptr;  // rows.count() rows of the frame's width, row rows.begin first
  PixelRect active;              // within rows; empty when they are all transparent
};

// One rank's pixels of some rows, as a blend reads them: `active`'s pixels in `format`, either
// row after row (`stride` pixels apart) or, when `runs`, as alternating counts of transparent
// and other pixels with the others' values; transparent outside `active`.
struct Piece {
  PixelRect active;
  WireFormat format = WireFormat::Float32;
  bool runs = false;
  const std::byte* data = nullptr;
  std::size_t bytes = 0;
  std::size_t stride = 0;  // pixels from one row of `active` to the next (raw pieces)
};

// How pieces travel: the options' wire format, and runs when --compress asks for them or,
// left to choose, when the model says they pay for a partial `transparentShare` transparent.
struct Wire {
  WireFormat format = WireFormat::Float32;
  bool runs = false;
};
Wire wireOf(const CompositeOptions& options, double transparentShare);

// Every rank's partial image's active rectangle, by rank (one small all-gather).
std::vector<PixelRect> activeRects(Communicator& comm, const PixelRect& mine);

// `rows` of what `held` holds, in place (float32, raw): no bytes copied.
Piece pieceOf(const Held& held, const Rows& rows, int width);

// A message on its way: header and converted body kept here until the communicator's flush,
// since sendParts leaves the bytes where they are.
struct Outgoing {
  std::int32_t header[9] = {};
  Message body;
};
// Sends `rows` of `held` to `destination`, unless their active part is empty (then the
// receiver expects nothing). Float32 raw goes straight from `held`'s pixels. Counts in `timer`
// pixels_sent (the active rectangle's) and, for runs, runs_bytes against runs_raw_bytes (what the
// same pixels take raw): the compression ratio as measured, which the model reads back.
void sendPiece(Communicator& comm, int destination, int tag, const Held& held, const Rows& rows, int width,
               const Wire& wire, Outgoing& outgoing, StageTimer& timer);
// The piece a rank sent for `rows` whose active part must be `expected` (empty: nothing was
// sent and nothing is read), read in place from `message`; throws vl3::Error on a message that
// does not match or is malformed.
Piece receivePiece(Communicator& comm, int source, int tag, const Rows& rows, const PixelRect& expected, int width,
                   Message& message);

// `rows` of a full frame of another rank's pixels (a partial, or its final rows' room) whose
// active rectangle is `active`, read where they lie in the memory the ranks share (float32,
// raw): nothing sent. Counts pixels_in_place in `timer`.
Piece inPlacePiece(const Rgba* frame, const PixelRect& active, const Rows& rows, int width, StageTimer& timer);
// In place, a rank may return only once no other reads its partial any more: every rank waits
// for every other. Timed as network on rank 0 only, where it waits for the others' final rows;
// elsewhere the wait follows the rank's work and holds up no stage of the frame.
void waitForEveryRank(Communicator& comm, StageTimer& timer);

// Blends `pieces` (front to back) over the rows `part` of `region`, into `out` (region rows
// of `width`, row region.begin first): afterwards every pixel of `part` is valid. On the CPU
// each piece is read where it lies; another blend engine gets them decoded to float.
void blendPieces(const std::vector<Piece>& pieces, const Rows& region, const Rows& part, int width, Rgba* out,
                 const CompositeOptions& options, StageTimer& timer);

// Gives `result` the frame's size unless it has it already (rank 0's result image).
void sizeFrame(Image& result, int width, int height);

inline constexpr int kGatherTag = 900;

}  // namespace vl3::compositing

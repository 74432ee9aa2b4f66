// MPI communicator. Each message travels as a lead (an 8-byte length and the first bytes),
// then chunks of at most 1 GiB under the same tag; MPI keeps messages between a pair in order.
#include "vl3/comm/mpi_communicator.hpp"

#include <malloc.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "vl3/error.hpp"

namespace vl3 {
namespace {

constexpr std::size_t kChunk = std::size_t{1} << 30;

std::string mpiErrorText(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  return std::string(text, static_cast<std::size_t>(length));
}

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw Error(std::string("MPI: ") + what + " failed: " + mpiErrorText(code));
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  // Compositing allocates image-sized messages every frame. By default glibc hands such
  // blocks back to the kernel on free, so every frame page-faults them in again, which
  // measured ten times slower than the transfer itself. Keep freed memory for reuse.
  mallopt(M_MMAP_MAX, 0);              // large blocks come from the heap too...
  mallopt(M_TRIM_THRESHOLD, 1 << 30);  // ...which keeps up to 1 GiB of freed memory
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) check(MPI_Init(&argc, &argv), "MPI_Init");
  // Errors come back as codes, so they become vl3::Error instead of killing the job silently.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
}

MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

bool MpiSession::launchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return true;
  return false;
}

void MpiSession::abortAll(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

// A message's first MPI message: its length, then its first bytes (a compositor's header), so
// that what follows is usually one contiguous block MPI moves in a single copy.
constexpr std::size_t kInline = 120;
constexpr std::size_t kLead = sizeof(std::uint64_t) + kInline;

struct MpiCommunicator::Pending {
  std::byte lead[kLead] = {};
  Message message;  // send's own bytes; sendParts leaves the caller's where they are
  std::vector<MPI_Request> requests;
};

MpiCommunicator::MpiCommunicator() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;
  int onNode = 1;
  if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
    MPI_Comm_size(node, &onNode);
    MPI_Comm_free(&node);
  }
  oversubscribed_ = onNode > static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// MPI's own waits spin. With more ranks than cores, a rank that spins while waiting for
// another takes the core that rank needs (4 ranks on 2 cores rendered 2-4x slower than
// the cores' fair share). Then poll, and sleep briefly between polls.
void MpiCommunicator::wait(int count, void* requests) const {
  auto* list = static_cast<MPI_Request*>(requests);
  if (!oversubscribed_) {
    check(MPI_Waitall(count, list, MPI_STATUSES_IGNORE), "MPI_Waitall");
    return;
  }
  for (int polls = 0;; ++polls) {
    int done = 0;
    check(MPI_Testall(count, list, &done, MPI_STATUSES_IGNORE), "MPI_Testall");
    if (done) return;
    if (polls > 16) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
}

MpiCommunicator::~MpiCommunicator() {
  try {
    flush();
  } catch (...) {
  }
}

void MpiCommunicator::send(int destination, int tag, Message message) {
  auto pending = std::make_unique<Pending>();
  pending->message = std::move(message);
  const std::vector<Bytes> parts{{pending->message.data(), pending->message.size()}};  // before the move below
  post(destination, tag, parts, std::move(pending));
}

Message MpiCommunicator::receive(int source, int tag) {
  Message message;
  receiveInto(source, tag, message);
  return message;
}

void MpiCommunicator::receiveInto(int source, int tag, Message& into) {
  std::byte lead[kLead];
  MPI_Request request;
  check(MPI_Irecv(lead, static_cast<int>(kLead), MPI_BYTE, source, tag, MPI_COMM_WORLD, &request), "MPI_Irecv");
  wait(1, &request);
  std::uint64_t length = 0;
  std::memcpy(&length, lead, sizeof length);
  const std::size_t inlined = std::min<std::uint64_t>(kInline, length);
  into.resize(length);
  if (inlined) std::memcpy(into.data(), lead + sizeof length, inlined);
  std::vector<MPI_Request> chunks;
  for (std::size_t offset = inlined; offset < into.size(); offset += kChunk) {
    const auto bytes = static_cast<int>(std::min(kChunk, into.size() - offset));
    chunks.emplace_back();
    check(MPI_Irecv(into.data() + offset, bytes, MPI_BYTE, source, tag, MPI_COMM_WORLD, &chunks.back()), "MPI_Irecv");
  }
  wait(static_cast<int>(chunks.size()), chunks.data());
  countReceived(into.size());
}

namespace {

// The parts' bytes from `offset`, at most kChunk of them, as one derived type over absolute
// addresses (sent from MPI_BOTTOM): each chunk is the message its receive expects.
MPI_Datatype chunkType(const std::vector<Communicator::Bytes>& parts, std::size_t& part, std::size_t& within) {
  std::vector<int> lengths;
  std::vector<MPI_Aint> addresses;
  std::size_t room = kChunk;
  while (part < parts.size() && room > 0) {
    const std::size_t take = std::min(room, parts[part].size - within);
    if (take > 0) {
      MPI_Aint address;
      MPI_Get_address(static_cast<const std::byte*>(parts[part].data) + within, &address);
      addresses.push_back(address);
      lengths.push_back(static_cast<int>(take));
    }
    room -= take;
    within += take;
    if (within == parts[part].size) {
      ++part;
      within = 0;
    }
  }
  MPI_Datatype type;
  check(MPI_Type_create_hindexed(static_cast<int>(lengths.size()), lengths.data(), addresses.data(), MPI_BYTE, &type),
        "MPI_Type_create_hindexed");
  check(MPI_Type_commit(&type), "MPI_Type_commit");
  return type;
}

}  // namespace

void MpiCommunicator::sendParts(int destination, int tag, const std::vector<Bytes>& parts) {
  post(destination, tag, parts, std::make_unique<Pending>());
}

void MpiCommunicator::post(int destination, int tag, const std::vector<Bytes>& parts,
                           std::unique_ptr<Pending> pending) {
  std::uint64_t length = 0;
  for (const Bytes& part : parts) length += part.size;
  countSent(length);
  Pending& p = *pending;
  std::memcpy(p.lead, &length, sizeof length);
  // The first bytes ride in the lead; `rest` are the parts after them.
  std::vector<Bytes> rest;
  std::size_t inlined = 0;
  for (const Bytes& part : parts) {
    const std::size_t take = std::min(kInline - inlined, part.size);
    if (take) std::memcpy(p.lead + sizeof length + inlined, part.data, take);
    inlined += take;
    if (take < part.size) rest.push_back({static_cast<const std::byte*>(part.data) + take, part.size - take});
  }
  p.requests.emplace_back();
  check(MPI_Isend(p.lead, static_cast<int>(sizeof length + inlined), MPI_BYTE, destination, tag, MPI_COMM_WORLD,
                  &p.requests.back()),
        "MPI_Isend");
  std::size_t part = 0, within = 0;
  for (std::size_t offset = inlined; offset < length; offset += kChunk) {
    p.requests.emplace_back();
    if (rest.size() == 1) {  // one block: plain bytes, which shared memory moves in one copy
      const auto bytes = static_cast<int>(std::min<std::uint64_t>(kChunk, length - offset));
      check(MPI_Isend(static_cast<const std::byte*>(rest[0].data) + (offset - inlined), bytes, MPI_BYTE, destination,
                      tag, MPI_COMM_WORLD, &p.requests.back()),
            "MPI_Isend");
      continue;
    }
    MPI_Datatype type = chunkType(rest, part, within);
    check(MPI_Isend(MPI_BOTTOM, 1, type, destination, tag, MPI_COMM_WORLD, &p.requests.back()), "MPI_Isend");
    MPI_Type_free(&type);  // freed once the send that uses it completes
  }
  pending_.push_back(std::move(pending));
}

void MpiCommunicator::flush() {
  for (auto& pending : pending_) wait(static_cast<int>(pending->requests.size()), pending->requests.data());
  pending_.clear();
}

namespace {

// One window over the node's ranks; each rank's segment found by MPI_Win_shared_query.
class MpiSegments final : public SharedSegments {
 public:
  MpiSegments(MPI_Comm node, MPI_Win window, int ranks) : node_(node), window_(window) {
    for (int r = 0; r < ranks; ++r) {
      MPI_Aint bytes = 0;
      int unit = 0;
      std::byte* base = nullptr;
      check(MPI_Win_shared_query(window_, r, &bytes, &unit, &base), "MPI_Win_shared_query");
      segments_.push_back(base);
    }
  }
  // Not released: freeing is collective, and a rank on its way out after a failure would wait
  // there for ranks that never come. MPI_Finalize frees the window.
  ~MpiSegments() override = default;
  std::byte* segment(int rank) const override { return segments_.at(static_cast<std::size_t>(rank)); }
  void release() override {
    segments_.clear();
    check(MPI_Win_free(&window_), "MPI_Win_free");
    MPI_Comm_free(&node_);
  }

 private:
  MPI_Comm node_;
  MPI_Win window_;
  std::vector<std::byte*> segments_;
};

}  // namespace

std::unique_ptr<SharedSegments> MpiCommunicator::shareMemory(std::size_t bytes, std::string& why) {
  MPI_Comm node;
  check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
  int onNode = 0;
  MPI_Comm_size(node, &onNode);
  if (onNode != size_) {  // the same answer on every rank: some rank's node lacks another
    MPI_Comm_free(&node);
    why = "the " + std::to_string(size_) + " ranks are on more than one node (this one has " + std::to_string(onNode) +
          ")";
    return nullptr;
  }
  MPI_Comm_set_errhandler(node, MPI_ERRORS_RETURN);
  MPI_Info info;
  MPI_Info_create(&info);
  MPI_Info_set(info, "alloc_shared_noncontig", "true");  // each segment on its own rank's pages
  std::byte* base = nullptr;
  MPI_Win window = MPI_WIN_NULL;
  const int code = MPI_Win_allocate_shared(static_cast<MPI_Aint>(bytes), 1, info, node, &base, &window);
  MPI_Info_free(&info);
  int allocated = code == MPI_SUCCESS ? 1 : 0, everywhere = 0;
  check(MPI_Allreduce(&allocated, &everywhere, 1, MPI_INT, MPI_MIN, node), "MPI_Allreduce");
  if (!everywhere) {
    if (allocated) MPI_Win_free(&window);
    MPI_Comm_free(&node);
    why = "MPI_Win_allocate_shared failed" + (allocated ? std::string(" on another rank") : ": " + mpiErrorText(code));
    return nullptr;
  }
  why.clear();
  return std::make_unique<MpiSegments>(node, window, size_);
}

void MpiCommunicator::barrier() {
  MPI_Request request;
  check(MPI_Ibarrier(MPI_COMM_WORLD, &request), "MPI_Ibarrier");
  wait(1, &request);
}

namespace {

// Where each rank's bytes lie in a gathered buffer: MPI's int counts and displacements.
struct GatherLayout {
  std::vector<int> counts, offsets;
  std::uint64_t total = 0;
};

GatherLayout layoutOf(const std::vector<std::uint64_t>& lengths, const char* what) {
  GatherLayout layout;
  for (const std::uint64_t length : lengths) {
    layout.counts.push_back(static_cast<int>(length));
    layout.offsets.push_back(static_cast<int>(layout.total));
    layout.total += length;
  }
  // MPI counts and displacements are ints; what vl3 gathers (texts, encoded pieces) stays far below.
  if (layout.total > kChunk)
    throw Error(std::string("MPI: ") + what + " of " + std::to_string(layout.total) + " bytes");
  return layout;
}

std::vector<Message> splitGathered(const Message& all, const GatherLayout& layout) {
  std::vector<Message> parts;
  for (std::size_t r = 0; r < layout.counts.size(); ++r) {
    const auto begin = all.begin() + layout.offsets[r];
    parts.emplace_back(begin, begin + layout.counts[r]);
  }
  return parts;
}

}  // namespace

std::vector<Message> MpiCommunicator::allGather(const Message& mine) {
  const auto length = static_cast<std::uint64_t>(mine.size());
  std::vector<std::uint64_t> lengths(static_cast<std::size_t>(size_));
  MPI_Request request;
  check(MPI_Iallgather(&length, 1, MPI_UINT64_T, lengths.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD, &request),
        "MPI_Iallgather");
  wait(1, &request);
  const GatherLayout layout = layoutOf(lengths, "allGather");
  Message all(layout.total);
  check(MPI_Iallgatherv(mine.data(), static_cast<int>(mine.size()), MPI_BYTE, all.data(), layout.counts.data(),
                        layout.offsets.data(), MPI_BYTE, MPI_COMM_WORLD, &request),
        "MPI_Iallgatherv");
  wait(1, &request);
  return splitGathered(all, layout);
}

std::vector<Message> MpiCommunicator::gather(int root, const Message& mine) {
  const auto length = static_cast<std::uint64_t>(mine.size());
  if (length > kChunk) throw Error("MPI: gather of " + std::to_string(length) + " bytes from one rank");
  std::vector<std::uint64_t> lengths(rank_ == root ? static_cast<std::size_t>(size_) : 0);
  MPI_Request request;
  check(MPI_Igather(&length, 1, MPI_UINT64_T, lengths.data(), 1, MPI_UINT64_T, root, MPI_COMM_WORLD, &request),
        "MPI_Igather");
  wait(1, &request);
  const GatherLayout layout = layoutOf(lengths, "gather");  // empty off the root
  Message all(layout.total);
  check(MPI_Igatherv(mine.data(), static_cast<int>(mine.size()), MPI_BYTE, all.data(), layout.counts.data(),
                     layout.offsets.data(), MPI_BYTE, root, MPI_COMM_WORLD, &request),
        "MPI_Igatherv");
  wait(1, &request);
  return splitGathered(all, layout);
}

}  // namespace vl3

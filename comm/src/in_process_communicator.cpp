// In-process communicator: ranks are threads, messages are queued per
// (source, destination, tag) under one mutex. Used by the compositor tests.
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <tuple>

#include "vl3/comm/in_process.hpp"
#include "vl3/error.hpp"

namespace vl3 {
namespace {

struct PostOffice {
  explicit PostOffice(int ranks) : size(ranks) {}
  const int size;
  std::mutex mutex;
  std::condition_variable arrived;
  std::map<std::tuple<int, int, int>, std::deque<Message>> boxes;  // (source, destination, tag)
  bool aborted = false;
  // Barrier state.
  int waiting = 0;
  long generation = 0;
  // Every rank's shared segments, freed when the run ends: a rank may read another's until then.
  std::vector<std::unique_ptr<std::byte[]>> segments;
};

constexpr int kGatherTag = -1000;

// The ranks are threads of one process: each segment is heap memory of the rank that asked for
// it, which every rank reads and writes, kept by the run until it ends (PostOffice::segments).
class InProcessSegments final : public SharedSegments {
 public:
  InProcessSegments(Communicator& comm, std::vector<std::byte*> segments)
      : comm_(comm), segments_(std::move(segments)) {}
  std::byte* segment(int rank) const override { return segments_.at(static_cast<std::size_t>(rank)); }
  void release() override {
    comm_.barrier();  // no rank uses them any more; the run frees them
    segments_.clear();
  }

 private:
  Communicator& comm_;
  std::vector<std::byte*> segments_;
};

class InProcessCommunicator final : public Communicator {
 public:
  InProcessCommunicator(PostOffice& office, int rank) : office_(office), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return office_.size; }

  void send(int destination, int tag, Message message) override {
    countSent(message.size());
    post(destination, tag, std::move(message));
  }

  Message receive(int source, int tag) override {
    Message message = take(source, tag);
    countReceived(message.size());
    return message;
  }

  void flush() override {}

  std::unique_ptr<SharedSegments> shareMemory(std::size_t bytes, std::string& why) override {
    std::byte* mine = nullptr;
    {
      std::lock_guard lock(office_.mutex);
      mine = office_.segments.emplace_back(new std::byte[bytes]).get();
    }
    Message address(sizeof mine);
    std::memcpy(address.data(), &mine, sizeof mine);
    std::vector<std::byte*> segments;
    for (const Message& theirs : allGather(address)) {
      std::byte* base = nullptr;
      std::memcpy(&base, theirs.data(), sizeof base);
      segments.push_back(base);
    }
    why.clear();
    return std::make_unique<InProcessSegments>(*this, std::move(segments));
  }

  void barrier() override {
    std::unique_lock lock(office_.mutex);
    const long generation = office_.generation;
    if (++office_.waiting == office_.size) {
      office_.waiting = 0;
      ++office_.generation;
      office_.arrived.notify_all();
      return;
    }
    office_.arrived.wait(lock, [&] { return office_.generation != generation || office_.aborted; });
    if (office_.aborted) throw Error("rank " + std::to_string(rank_) + ": another rank failed");
  }

  std::vector<Message> allGather(const Message& mine) override {
    for (int r = 0; r < size(); ++r)
      if (r != rank_) post(r, kGatherTag, mine);
    return takeFromEach(mine);
  }

  std::vector<Message> gather(int root, const Message& mine) override {
    if (rank_ != root) {
      post(root, kGatherTag, mine);
      return {};
    }
    return takeFromEach(mine);
  }

 private:
  // Collectives go by post and take, uncounted, as MPI's collectives are.
  void post(int destination, int tag, Message message) {
    checkPeer(destination);
    std::lock_guard lock(office_.mutex);
    office_.boxes[{rank_, destination, tag}].push_back(std::move(message));
    office_.arrived.notify_all();
  }

  Message take(int source, int tag) {
    checkPeer(source);
    std::unique_lock lock(office_.mutex);
    auto& box = office_.boxes[{source, rank_, tag}];
    office_.arrived.wait(lock, [&] { return !box.empty() || office_.aborted; });
    if (box.empty()) throw Error("rank " + std::to_string(rank_) + ": another rank failed");
    Message message = std::move(box.front());
    box.pop_front();
    return message;
  }

  std::vector<Message> takeFromEach(const Message& mine) {
    std::vector<Message> all(static_cast<std::size_t>(size()));
    for (int r = 0; r < size(); ++r) all[static_cast<std::size_t>(r)] = r == rank_ ? mine : take(r, kGatherTag);
    return all;
  }

  void checkPeer(int peer) const {
    if (peer < 0 || peer >= office_.size || peer == rank_)
      throw Error("internal: rank " + std::to_string(rank_) + " addressed rank " + std::to_string(peer));
  }

  PostOffice& office_;
  int rank_;
};

}  // namespace

void runInProcess(int ranks, const std::function<void(Communicator&)>& body) {
  if (ranks < 1) throw Error("in-process run needs at least one rank");
  PostOffice office(ranks);
  std::exception_ptr firstError;  // the original failure, not the ranks it woke
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      InProcessCommunicator comm(office, r);
      try {
        body(comm);
      } catch (...) {
        std::lock_guard lock(office.mutex);
        if (!firstError) firstError = std::current_exception();
        office.aborted = true;  // wake ranks waiting on this one
        office.arrived.notify_all();
      }
    });
  for (auto& thread : threads) thread.join();
  if (firstError) std::rethrow_exception(firstError);
}

}  // namespace vl3

// Message passing between ranks (docs/architecture.md): an MPI implementation for real
// runs and an in-process one (threads) so every compositor is tested without mpiexec.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vl3 {

using Message = std::vector<std::byte>;

// Text as a message's bytes, and back (errors, scenes and commands that ranks exchange).
inline Message toMessage(const std::string& text) {
  const auto* bytes = reinterpret_cast<const std::byte*>(text.data());
  return Message(bytes, bytes + text.size());
}
inline std::string toText(const Message& message) {
  return std::string(reinterpret_cast<const char*>(message.data()), message.size());
}

// Memory that every rank reads and writes in place, where the ranks share one node's: a
// segment of each rank's, allocated by all of them together (docs/distributed.md, "In place on
// one node"). Released by all together with release(); a handle dropped without it keeps its
// memory until the process ends, so a rank on its way out after a failure waits for no other.
class SharedSegments {
 public:
  virtual ~SharedSegments() = default;
  // Rank r's segment: this rank's own, or another's, read and written where it lies.
  virtual std::byte* segment(int rank) const = 0;
  // Collective: gives the memory back; no segment may be used after it.
  virtual void release() = 0;
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Buffered send: returns without waiting for the receiver (call flush() before
  // reusing nothing; the message is owned by the communicator).
  virtual void send(int destination, int tag, Message message) = 0;
  // Blocks until the message from `source` with `tag` arrives; messages between a
  // pair of ranks with the same tag arrive in the order they were sent.
  virtual Message receive(int source, int tag) = 0;

  // Bytes a message is made of, left where they are.
  struct Bytes {
    const void* data = nullptr;
    std::size_t size = 0;
  };
  // As send, of `parts` one after another, without copying them into a message: they must
  // stay unchanged until flush(). This default copies (the in-process ranks share memory).
  virtual void sendParts(int destination, int tag, const std::vector<Bytes>& parts);
  // As receive, into `into` (resized to the message; a buffer kept across frames keeps its
  // pages, so a large receive touches no fresh memory). This default moves the message in.
  virtual void receiveInto(int source, int tag, Message& into) { into = receive(source, tag); }
  // Collective: a segment of `bytes` (each rank its own size) on every rank, where all ranks
  // share one node's memory; else null on every rank and `why` says why. This default has none.
  virtual std::unique_ptr<SharedSegments> shareMemory(std::size_t bytes, std::string& why);
  // Waits until every send of this rank has left.
  virtual void flush() = 0;
  virtual void barrier() = 0;
  // Every rank's `mine`, indexed by rank, on every rank.
  virtual std::vector<Message> allGather(const Message& mine) = 0;
  // Every rank's `mine`, indexed by rank, on `root` only (others get an empty vector). Not
  // counted in bytesSent: what it carries (the encoded pieces) is counted by its caller.
  virtual std::vector<Message> gather(int root, const Message& mine) = 0;

  double bytesSent() const { return bytesSent_; }
  double bytesReceived() const { return bytesReceived_; }
  double messagesSent() const { return messagesSent_; }

 protected:
  void countSent(std::size_t bytes) {
    bytesSent_ += static_cast<double>(bytes);
    messagesSent_ += 1;
  }
  void countReceived(std::size_t bytes) { bytesReceived_ += static_cast<double>(bytes); }

 private:
  double bytesSent_ = 0, bytesReceived_ = 0, messagesSent_ = 0;
};

}  // namespace vl3

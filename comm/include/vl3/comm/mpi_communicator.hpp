// Communicator over MPI: non-blocking buffered sends, probed receives, messages of
// any size (sent as a length then chunks under 1 GiB, so MPI's int counts suffice).
#pragma once
#include <memory>
#include <vector>

#include "vl3/communicator.hpp"

namespace vl3 {

// Initialises MPI on construction (once per process) and finalises it on destruction.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  // True when this process was started by mpiexec/mpirun (Open MPI or PMIx variables).
  static bool launchedByMpi();
  // Ends every rank at once with `code` (used when a rank fails mid-exchange).
  [[noreturn]] static void abortAll(int code);
};

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator();
  ~MpiCommunicator() override;
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void send(int destination, int tag, Message message) override;
  Message receive(int source, int tag) override;
  // Straight from the parts (an MPI derived type over their addresses) into `into`.
  void sendParts(int destination, int tag, const std::vector<Bytes>& parts) override;
  void receiveInto(int source, int tag, Message& into) override;
  // An MPI-3 shared window over the ranks, when they are all on one node.
  std::unique_ptr<SharedSegments> shareMemory(std::size_t bytes, std::string& why) override;
  void flush() override;
  void barrier() override;
  std::vector<Message> allGather(const Message& mine) override;
  std::vector<Message> gather(int root, const Message& mine) override;
  // True when this node runs more ranks than it has cores: waits then sleep between
  // polls instead of spinning, so that waiting ranks leave the cores to working ones.
  bool oversubscribed() const { return oversubscribed_; }

 private:
  struct Pending;
  void post(int destination, int tag, const std::vector<Bytes>& parts, std::unique_ptr<Pending> pending);
  void wait(int count, void* requests) const;
  int rank_ = 0, size_ = 1;
  bool oversubscribed_ = false;
  std::vector<std::unique_ptr<Pending>> pending_;
};

}  // namespace vl3

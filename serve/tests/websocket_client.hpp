// Test clients of `vl3 serve`: the server as a child process on 127.0.0.1 (a free port, its URL
// read from its first line), a blocking WebSocket client and an HTTP GET, all over Boost.Beast,
// every wait bounded in time.
#pragma once
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vl3/serve/wire.hpp"

namespace vl3::serve::test {

using std::chrono::milliseconds;

class ServeProcess {
 public:
  // Runs `[launcher] vl3 serve ARGS --listen 127.0.0.1:0` and waits (bounded) for its URL line.
  explicit ServeProcess(const std::vector<std::string>& args, const std::vector<std::string>& launcher = {});
  ~ServeProcess();
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;
  unsigned short port() const { return port_; }
  const std::string& token() const { return token_; }
  pid_t pid() const { return pid_; }
  // Sends `signal` and waits up to `limit` for the exit; the status, or nothing on timeout.
  std::optional<int> stop(int signal, milliseconds limit);
  std::optional<int> waitExit(milliseconds limit);
  std::string errorOutput() const;  // what it wrote to stderr so far
  long residentKiB() const;         // from /proc

 private:
  pid_t pid_ = -1;
  int stdout_ = -1;
  std::string stderrPath_;
  unsigned short port_ = 0;
  std::string token_;
  std::optional<int> status_;
};

struct HttpResult {
  int status = 0;
  std::string contentType;
  std::string body;
};
HttpResult httpGet(unsigned short port, const std::string& target, milliseconds timeout = milliseconds(30000));

// A frame's pieces as they came (one message each), the last one's header, and the first one's
// image (the whole frame's, when it came in one piece).
struct WholeFrame {
  nlohmann::json header;
  std::vector<std::uint8_t> image;
  std::vector<FrameMessage> pieces;
};

struct Received {
  bool binary = false;
  std::string text;
  FrameMessage frame;
};

class WebSocketClient {
 public:
  // Opens ws://127.0.0.1:PORT/TARGET; throws std::runtime_error holding the HTTP status when refused.
  WebSocketClient(unsigned short port, const std::string& target, const std::string& origin = "");
  ~WebSocketClient();
  void sendText(const std::string& text);
  void sendBinary(const std::vector<std::uint8_t>& bytes);
  // The next message, or nothing when none came within `timeout` (or the server closed).
  std::optional<Received> read(milliseconds timeout);
  // Messages until every piece of a frame has arrived (texts into `texts`); acknowledges it
  // when `ack`.
  std::optional<WholeFrame> nextFrame(milliseconds timeout, std::vector<std::string>* texts = nullptr, bool ack = true);
  // Texts until one whose JSON "type" is `type`.
  std::optional<nlohmann::json> nextText(const std::string& type, milliseconds timeout);
  bool closedByServer() const { return closed_; }
  std::string lastError() const;  // why the connection ended, if it did
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool closed_ = false;
};

// The status a refused WebSocket upgrade got (0 when it was accepted).
int upgradeStatus(unsigned short port, const std::string& target, const std::string& origin = "");

}  // namespace vl3::serve::test

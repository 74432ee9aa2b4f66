// The network side of `vl3 serve`: HTTP routes and WebSocket clients over Boost.Beast on one
// network thread, which never renders and never calls MPI. Every route checks the token; a
// WebSocket upgrade checks its Origin; every queue is bounded.
#pragma once
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vl3/serve/outbox.hpp"

namespace vl3::serve {

struct HttpReply {
  int status = 200;
  std::string contentType = "text/plain; charset=utf-8";
  std::string body;
};

struct HttpRequest {
  std::string path;                          // without the query
  std::map<std::string, std::string> query;  // decoded, the token among them
};

// One WebSocket client, as the render loop sees it. Every call may come from any thread.
class ClientLink {
 public:
  virtual ~ClientLink() = default;
  virtual int id() const = 0;
  // Through the client's Outbox (outbox.hpp): bounded texts, and the latest frame.
  virtual void sendText(std::string text) = 0;
  virtual void offerFrame(std::shared_ptr<const OutgoingFrame> frame) = 0;
  virtual void acknowledge(std::int64_t seq) = 0;
  // Frames bring this client only the pieces of `region` (a wall's tile); -1, the default: all.
  virtual void showOnly(int region) = 0;
  // The query of the address it connected to (/ws?token=...&tile=C,R), decoded.
  virtual const std::map<std::string, std::string>& query() const = 0;
  virtual void close() = 0;
  // Errors this client has caused so far (the render loop closes it after kMaxClientErrors).
  virtual int countError() = 0;
  virtual nlohmann::json stats() const = 0;  // frames sent and dropped
};

inline constexpr int kMaxClientErrors = 100;

struct ServerHandlers {
  // Any GET but /ws, the token already checked: call `respond` once, from any thread.
  std::function<void(const HttpRequest&, std::function<void(HttpReply)> respond)> get;
  // A WebSocket upgrade to /ws, the token and Origin checked: empty to accept, else why not
  // (the reply is a 400 with it). On the network thread.
  std::function<std::string(const HttpRequest&)> admit;
  std::function<void(const std::shared_ptr<ClientLink>&)> opened;
  std::function<void(ClientLink&, const std::string& text)> text;  // on the network thread
  std::function<void(ClientLink&)> closed;
};

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;  // 0: any free port
  std::string token;
  int maxClients = 8;
  std::chrono::milliseconds requestTimeout{5000};  // for a request's headers to arrive
};

class HttpServer {
 public:
  HttpServer(ServerOptions options, ServerHandlers handlers);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  // Binds and starts the network thread; throws vl3::Error naming the address when it cannot.
  void start();
  unsigned short port() const;
  // Closes every connection and joins the network thread. With a `grace`, WebSocket clients
  // first get what waits for them (an error saying why the server stops) and a close frame,
  // for at most that long.
  void stop(std::chrono::milliseconds grace = std::chrono::milliseconds(0));

  class Impl;  // Beast's side, in http_server.cpp alone

 private:
  std::unique_ptr<Impl> impl_;
};

// Equal without a timing that depends on where they differ (tokens).
bool sameSecret(const std::string& a, const std::string& b);
// A random 128-bit token, as 32 hex digits.
std::string randomToken();
bool isLoopback(const std::string& host);

}  // namespace vl3::serve

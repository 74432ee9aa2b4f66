// Boost.Beast behind HttpServer: the only file that includes Beast (its headers cost seconds).
// One io_context on one thread runs every connection, so no connection state needs a lock;
// other threads reach a connection only through net::post.
#include "vl3/serve/http_server.hpp"

#include <array>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "vl3/error.hpp"
#include "vl3/serve/wire.hpp"

namespace vl3::serve {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

bool sameSecret(const std::string& a, const std::string& b) {
  unsigned char difference = a.size() == b.size() ? 0 : 1;
  const std::string& longer = a.size() >= b.size() ? a : b;
  for (std::size_t i = 0; i < longer.size(); ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    difference = static_cast<unsigned char>(difference | (x ^ y));
  }
  return difference == 0;
}

std::string randomToken() {
  std::random_device device;  // the kernel's entropy on Linux
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (int i = 0; i < 4; ++i) {
    const std::uint32_t word = device();
    for (int nibble = 0; nibble < 8; ++nibble) token += kHex[(word >> (4 * nibble)) & 0xF];
  }
  return token;
}

bool isLoopback(const std::string& host) {
  boost::system::error_code ec;
  const auto address = net::ip::make_address(host, ec);
  return host == "localhost" || (!ec && address.is_loopback());
}

namespace {

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// A query component with %XX and '+' decoded; a broken escape stays as it is.
std::string percentDecoded(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '+') {
      out += ' ';
    } else if (text[i] == '%' && i + 2 < text.size() && hexValue(text[i + 1]) >= 0 && hexValue(text[i + 2]) >= 0) {
      out += static_cast<char>(hexValue(text[i + 1]) * 16 + hexValue(text[i + 2]));
      i += 2;
    } else {
      out += text[i];
    }
  }
  return out;
}

HttpRequest splitTarget(std::string_view target) {
  HttpRequest request;
  const auto question = target.find('?');
  request.path = std::string(target.substr(0, question));
  if (question == std::string_view::npos) return request;
  std::string_view rest = target.substr(question + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const auto equals = pair.find('=');
    const std::string key = percentDecoded(pair.substr(0, equals));
    if (!key.empty() && !request.query.count(key))
      request.query[key] = equals == std::string_view::npos ? "" : percentDecoded(pair.substr(equals + 1));
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return request;
}

}  // namespace

// What stop() needs of every open connection.
class Connection {
 public:
  virtual ~Connection() = default;
  virtual void forceClose() = 0;
};

class HttpServer::Impl {
 public:
  Impl(ServerOptions serverOptions, ServerHandlers serverHandlers)
      : options(std::move(serverOptions)), handlers(std::move(serverHandlers)), acceptor(io) {}

  ServerOptions options;
  ServerHandlers handlers;
  net::io_context io{1};
  tcp::acceptor acceptor;
  std::thread thread;
  unsigned short boundPort = 0;
  int connections = 0;          // TCP connections open (network thread only)
  std::atomic<int> clients{0};  // WebSocket clients among them (read by stop() off the thread)
  std::set<ClientLink*> links;  // those clients, for a graceful stop (network thread only)
  int nextClientId = 1;
  std::set<std::shared_ptr<Connection>> live;  // every connection, so stop() can close them

  int maxConnections() const { return 4 * options.maxClients + 8; }
  void accept();
};

namespace {

class WebSocketClient;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

http::response<http::string_body> makeResponse(unsigned version, bool keepAlive, const HttpReply& reply) {
  http::response<http::string_body> response{static_cast<http::status>(reply.status), version};
  response.set(http::field::server, "vl3");
  response.set(http::field::content_type, reply.contentType);
  response.set(http::field::cache_control, "no-store");
  response.set("X-Content-Type-Options", "nosniff");
  response.keep_alive(keepAlive);
  response.body() = reply.body;
  response.prepare_payload();
  return response;
}

HttpReply textReply(int status, const std::string& text) { return {status, "text/plain; charset=utf-8", text + "\n"}; }

// The server's own origin as a browser at `host` (the Host header) names it.
bool sameOrigin(const beast::string_view origin, const beast::string_view host) {
  return !host.empty() && origin == "http://" + std::string(host);
}

class WebSocketClient final : public ClientLink,
                              public Connection,
                              public std::enable_shared_from_this<WebSocketClient> {
 public:
  WebSocketClient(HttpServer::Impl& server, tcp::socket socket, int id, std::map<std::string, std::string> query)
      : server_(server), ws_(std::move(socket)), id_(id), query_(std::move(query)) {}

  void start(http::request<http::empty_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(1 << 20);  // past the client limit, so an oversized message gets its reply
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->finish();
      self->open_ = true;
      self->server_.links.insert(self.get());
      if (self->server_.handlers.opened) self->server_.handlers.opened(self);
      self->read();
    });
  }

  int id() const override { return id_; }
  const std::map<std::string, std::string>& query() const override { return query_; }

  void showOnly(int region) override {
    net::post(server_.io, [self = shared_from_this(), region] { self->region_ = region; });
  }

  void sendText(std::string text) override {
    net::post(server_.io, [self = shared_from_this(), text = std::move(text)]() mutable {
      self->outbox_.pushText(std::move(text));
      self->pump();
    });
  }

  void offerFrame(std::shared_ptr<const OutgoingFrame> frame) override {
    net::post(server_.io, [self = shared_from_this(), frame = std::move(frame)]() mutable {
      self->outbox_.offerFrame(std::move(frame));
      self->pump();
    });
  }

  void acknowledge(std::int64_t seq) override {
    net::post(server_.io, [self = shared_from_this(), seq] {
      self->outbox_.acknowledge(seq);
      self->pump();
    });
  }

  void close() override {
    net::post(server_.io, [self = shared_from_this()] {
      self->closing_ = true;
      self->pump();
    });
  }

  int countError() override { return ++errors_; }

  nlohmann::json stats() const override {
    return {{"frames_sent", framesSent_.load()},
            {"frames_dropped", framesDropped_.load()},
            {"texts_dropped", textsDropped_.load()}};  // atomics: stats() is read off the network thread
  }

  void forceClose() override {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->finish();
      if (!self->ws_.got_text()) {
        self->buffer_.consume(self->buffer_.size());
        self->sendText(errorMessage("message: binary messages are not accepted; send JSON text"));
        if (self->countError() >= kMaxClientErrors) self->close();
      } else {
        const std::string text = beast::buffers_to_string(self->buffer_.data());
        self->buffer_.consume(self->buffer_.size());
        if (self->server_.handlers.text) self->server_.handlers.text(*self, text);
      }
      self->read();
    });
  }

  // Starts the next write when none is running: what the outbox lets go, then a close that
  // was asked for.
  void pump() {
    if (writing_ || finished_ || !open_) return;
    auto item = closing_ ? std::nullopt : outbox_.next();
    framesDropped_ = outbox_.framesDropped();
    textsDropped_ = outbox_.textsDropped();
    if (item && item->frame) return writeFrame(std::move(item->frame));
    if (item) return writeText(std::move(item->text));
    if (closing_) {
      writing_ = true;
      ws_.async_close(websocket::close_code::normal, [self = shared_from_this()](beast::error_code) {
        self->writing_ = false;
        self->finish();
      });
    }
  }

  void writeText(std::string text) {
    writing_ = true;
    outText_ = std::move(text);
    ws_.text(true);
    ws_.async_write(net::buffer(outText_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) return self->finish();
      self->pump();
    });
  }

  // The frame's pieces for this client, one message each (header, then the piece's bytes), with
  // no other message between them.
  void writeFrame(std::shared_ptr<const OutgoingFrame> frame) {
    writing_ = true;
    outFrame_ = std::move(frame);
    outPieces_.clear();
    outFrameBytes_ = 0;
    for (std::size_t i = 0; i < outFrame_->pieces.size(); ++i)
      if (region_ < 0 || outFrame_->pieces[i].region == region_) {
        outPieces_.push_back(i);
        outFrameBytes_ += outFrame_->pieces[i].bytes.size();
      }
    outPiece_ = 0;
    writePiece();
  }

  void writePiece() {
    nlohmann::json header = outFrame_->header;
    const auto mine = outFrame_->inputs.find(id_);
    const ReflectedInput input = mine == outFrame_->inputs.end() ? ReflectedInput{} : mine->second;
    header["input_seq"] = input.seq;
    header["input_wait_s"] = input.waitedSeconds;
    header["send_s"] = lastSendSeconds_;
    header["pieces"] = outPieces_.size();
    header["piece"] = outPiece_;
    header["frame_bytes"] = outFrameBytes_;
    static const std::vector<std::uint8_t> kNone;
    const auto& bytes = outPieces_.empty() ? kNone : outFrame_->pieces[outPieces_[outPiece_]].bytes;
    if (!outPieces_.empty()) {
      const auto& piece = outFrame_->pieces[outPieces_[outPiece_]];
      header["x"] = piece.rect.x0;
      header["y"] = piece.rect.y0;
      header["width"] = piece.rect.width();
      header["height"] = piece.rect.height();
      header["region"] = piece.region;
    }
    header["bytes"] = bytes.size();
    outPrefix_ = framePrefix(header);
    const std::array<net::const_buffer, 2> buffers{net::buffer(outPrefix_), net::buffer(bytes)};
    ws_.binary(true);
    ws_.async_write(buffers, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->writing_ = false;
        self->outFrame_.reset();
        return self->finish();
      }
      if (++self->outPiece_ < self->outPieces_.size()) return self->writePiece();
      self->writing_ = false;
      // The send stage: from the frame's encode to its last byte handed to TCP (the outbox's
      // wait for acks included); told with the next frame, the first that can know it.
      self->lastSendSeconds_ = secondsSince(self->outFrame_->ready);
      self->outFrame_.reset();
      ++self->framesSent_;
      self->pump();
    });
  }

  void finish() {
    if (finished_) return;
    finished_ = true;
    outbox_.clear();
    --server_.clients;
    --server_.connections;
    server_.links.erase(this);
    server_.live.erase(shared_from_this());
    if (open_ && server_.handlers.closed) server_.handlers.closed(*this);
    forceClose();
  }

  HttpServer::Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  int id_;
  double lastSendSeconds_ = 0;  // the network thread's only
  bool open_ = false, writing_ = false, closing_ = false, finished_ = false;
  Outbox outbox_;
  std::string outText_;
  std::shared_ptr<const OutgoingFrame> outFrame_;
  std::vector<std::size_t> outPieces_;  // this client's pieces of outFrame_
  std::size_t outPiece_ = 0, outFrameBytes_ = 0;
  std::vector<std::uint8_t> outPrefix_;
  std::map<std::string, std::string> query_;
  int region_ = -1;
  int errors_ = 0;
  std::atomic<long> framesSent_{0}, framesDropped_{0}, textsDropped_{0};
};

class HttpConnection final : public Connection, public std::enable_shared_from_this<HttpConnection> {
 public:
  HttpConnection(HttpServer::Impl& server, tcp::socket socket) : server_(server), stream_(std::move(socket)) {}

  void start() { read(); }

  void forceClose() override {
    beast::error_code ec;
    stream_.socket().close(ec);
  }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(1024);
    stream_.expires_after(server_.options.requestTimeout);
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted ||
          ec == net::error::connection_reset)
        return self->finish();
      if (ec) return self->reply(textReply(400, "bad request: " + ec.message()), false);
      self->handle();
    });
  }

  void handle() {
    auto request = parser_->release();
    const HttpRequest target = splitTarget(std::string_view(request.target().data(), request.target().size()));
    const auto token = target.query.find("token");
    if (token == target.query.end()) return reply(textReply(401, "a token is required: ?token=..."), false);
    if (!sameSecret(token->second, server_.options.token)) return reply(textReply(403, "wrong token"), false);
    if (websocket::is_upgrade(request)) return upgrade(std::move(request), target);
    if (request.method() != http::verb::get) return reply(textReply(405, "only GET is served"), false);
    stream_.expires_never();
    const bool keepAlive = request.keep_alive();
    const unsigned version = request.version();
    auto respond = [self = shared_from_this(), keepAlive, version](HttpReply result) {
      net::post(self->server_.io,
                [self, keepAlive, version, result = std::move(result)] { self->reply(result, keepAlive, version); });
    };
    if (!server_.handlers.get) return respond(textReply(404, "no such route"));
    server_.handlers.get(target, respond);
  }

  void upgrade(http::request<http::empty_body> request, const HttpRequest& target) {
    if (target.path != "/ws") return reply(textReply(404, "WebSocket is at /ws"), false);
    const auto origin = request[http::field::origin];
    if (!origin.empty() && !sameOrigin(origin, request[http::field::host]))
      return reply(textReply(403, "WebSocket from another origin refused: " + std::string(origin)), false);
    if (server_.handlers.admit)
      if (const std::string why = server_.handlers.admit(target); !why.empty())
        return reply(textReply(400, why), false);
    if (server_.clients >= server_.options.maxClients)
      return reply(textReply(503, "this server has its " + std::to_string(server_.options.maxClients) +
                                      " clients already (--max-clients)"),
                   false);
    ++server_.clients;
    stream_.expires_never();
    server_.live.erase(shared_from_this());
    auto client =
        std::make_shared<WebSocketClient>(server_, stream_.release_socket(), server_.nextClientId++, target.query);
    server_.live.insert(client);
    finished_ = true;  // the connection is the client's now: it counts it and closes it
    client->start(std::move(request));
  }

  void reply(const HttpReply& result, bool keepAlive, unsigned version = 11) {
    if (finished_) return;
    response_ = makeResponse(version, keepAlive, result);
    stream_.expires_after(std::chrono::seconds(30));  // a reader that never takes the reply
    http::async_write(stream_, response_, [self = shared_from_this(), keepAlive](beast::error_code ec, std::size_t) {
      if (ec || !keepAlive) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return self->finish();
      }
      self->read();
    });
  }

  void finish() {
    if (finished_) return;
    finished_ = true;
    --server_.connections;
    server_.live.erase(shared_from_this());
    forceClose();
  }

  HttpServer::Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  http::response<http::string_body> response_;
  bool finished_ = false;
};

}  // namespace

void HttpServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted) return;
    if (!ec) {
      if (connections >= maxConnections()) {
        // Over the limit: a short 503 without reading the request, then close.
        static const std::string kBusy =
            "HTTP/1.1 503 Service Unavailable\r\nContent-Length: 21\r\nConnection: close\r\n\r\ntoo many connections\n";
        beast::error_code ignored;
        net::write(socket, net::buffer(kBusy), ignored);
        socket.close(ignored);
      } else {
        ++connections;
        // Small messages (a frame's header, an error) go out at once rather than wait on
        // Nagle's algorithm for the peer's delayed acknowledgement.
        beast::error_code ignored;
        socket.set_option(tcp::no_delay(true), ignored);
        auto connection = std::make_shared<HttpConnection>(*this, std::move(socket));
        live.insert(connection);
        connection->start();
      }
    }
    accept();
  });
}

HttpServer::HttpServer(ServerOptions options, ServerHandlers handlers)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(handlers))) {}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  const std::string where = "--listen " + impl_->options.host + ":" + std::to_string(impl_->options.port);
  beast::error_code ec;
  const auto address =
      net::ip::make_address(impl_->options.host == "localhost" ? "127.0.0.1" : impl_->options.host, ec);
  if (ec) fail(where, "not an IP address: " + ec.message());
  const tcp::endpoint endpoint{address, impl_->options.port};
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec) impl_->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) fail(where, "cannot listen: " + ec.message());
  impl_->boundPort = impl_->acceptor.local_endpoint().port();
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->io.run(); });
}

unsigned short HttpServer::port() const { return impl_->boundPort; }

void HttpServer::stop(std::chrono::milliseconds grace) {
  if (!impl_->thread.joinable()) return;
  if (grace.count() > 0) {
    net::post(impl_->io, [impl = impl_.get()] {
      beast::error_code ignored;
      impl->acceptor.close(ignored);
      for (ClientLink* link : impl->links) link->close();
    });
    const auto deadline = std::chrono::steady_clock::now() + grace;
    while (impl_->clients > 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  net::post(impl_->io, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    for (const auto& connection : std::vector<std::shared_ptr<Connection>>(impl->live.begin(), impl->live.end()))
      connection->forceClose();
    impl->io.stop();
  });
  impl_->thread.join();
}

}  // namespace vl3::serve

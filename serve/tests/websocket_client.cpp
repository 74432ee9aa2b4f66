// The serve tests' clients: a child `vl3 serve`, HTTP GET and a WebSocket, every wait bounded.
#include "websocket_client.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "test_support.hpp"

namespace vl3::serve::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

ServeProcess::ServeProcess(const std::vector<std::string>& args, const std::vector<std::string>& launcher) {
  std::vector<std::string> argv = launcher;
  argv.push_back(VL3_BINARY);
  argv.push_back("serve");
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--listen");
  argv.push_back("127.0.0.1:0");
  stderrPath_ = vl3::test::temporaryPath("serve_stderr_" + std::to_string(::getpid()) + "_" +
                                         std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".txt");
  int pipeFds[2];
  if (::pipe(pipeFds) != 0) throw std::runtime_error("pipe failed");
  pid_ = ::fork();
  if (pid_ == 0) {
    ::dup2(pipeFds[1], 1);
    const int err = ::open(stderrPath_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) ::dup2(err, 2);
    ::close(pipeFds[0]);
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    ::execvp(raw[0], raw.data());
    ::_exit(127);
  }
  ::close(pipeFds[1]);
  stdout_ = pipeFds[0];
  // The URL line: after the load and the first frame, which a sanitizer build makes slow.
  std::string line;
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (Clock::now() < deadline) {
    pollfd fd{stdout_, POLLIN, 0};
    const int left = static_cast<int>(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()).count());
    if (::poll(&fd, 1, std::max(1, left)) <= 0) break;
    char c;
    if (::read(stdout_, &c, 1) != 1) break;
    if (c == '\n') {
      static const std::regex url(R"(http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_.~-]+))");
      std::smatch match;
      if (std::regex_search(line, match, url)) {
        port_ = static_cast<unsigned short>(std::stoi(match[1]));
        token_ = match[2];
        return;
      }
      line.clear();
    } else {
      line += c;
    }
  }
  const std::string why = errorOutput();
  stop(SIGKILL, milliseconds(5000));
  throw std::runtime_error("vl3 serve printed no URL: " + why);
}

ServeProcess::~ServeProcess() {
  if (!status_) stop(SIGKILL, milliseconds(5000));
  if (stdout_ >= 0) ::close(stdout_);
  std::remove(stderrPath_.c_str());
}

std::optional<int> ServeProcess::waitExit(milliseconds limit) {
  if (status_) return status_;
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return status_;
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  return std::nullopt;
}

std::optional<int> ServeProcess::stop(int signal, milliseconds limit) {
  if (status_) return status_;
  ::kill(pid_, signal);
  auto status = waitExit(limit);
  if (!status) {
    ::kill(pid_, SIGKILL);
    waitExit(milliseconds(5000));
  }
  return status;
}

std::string ServeProcess::errorOutput() const {
  std::ifstream in(stderrPath_);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

long ServeProcess::residentKiB() const {
  std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

namespace {

// Runs `io` until `done()` or the deadline; false on timeout.
template <class Done>
bool runUntil(net::io_context& io, Clock::time_point deadline, Done done) {
  io.restart();
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    io.run_one_for(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()) + milliseconds(1));
  }
  return true;
}

}  // namespace

HttpResult httpGet(unsigned short port, const std::string& target, milliseconds timeout) {
  net::io_context io;
  beast::tcp_stream stream(io);
  const auto deadline = Clock::now() + timeout;
  stream.expires_after(timeout);
  bool done = false;
  beast::error_code error;
  stream.async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port), [&](beast::error_code ec) {
    error = ec;
    done = true;
  });
  if (!runUntil(io, deadline, [&] { return done; }) || error) throw std::runtime_error("connect: " + error.message());
  http::request<http::empty_body> request{http::verb::get, target, 11};
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  done = false;
  http::async_write(stream, request, [&](beast::error_code ec, std::size_t) {
    error = ec;
    done = true;
  });
  if (!runUntil(io, deadline, [&] { return done; }) || error) throw std::runtime_error("write: " + error.message());
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(256 * 1024 * 1024);
  done = false;
  http::async_read(stream, buffer, parser, [&](beast::error_code ec, std::size_t) {
    error = ec;
    done = true;
  });
  if (!runUntil(io, deadline, [&] { return done; }) || error) throw std::runtime_error("read: " + error.message());
  auto response = parser.release();
  return {static_cast<int>(response.result_int()), std::string(response[http::field::content_type]), response.body()};
}

struct WebSocketClient::Impl {
  net::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  beast::flat_buffer buffer;
  std::deque<Received> inbox;
  bool failed = false;
  std::string error;

  void readNext() {
    ws.async_read(buffer, [this](beast::error_code ec, std::size_t) {
      if (ec) {
        failed = true;
        error = ec.message();
        return;
      }
      Received message;
      message.binary = !ws.got_text();
      const auto data = buffer.data();
      const auto* begin = static_cast<const std::uint8_t*>(data.data());
      if (message.binary)
        message.frame = parseFrameMessage(std::span<const std::uint8_t>(begin, data.size()));
      else
        message.text = beast::buffers_to_string(data);
      buffer.consume(buffer.size());
      inbox.push_back(std::move(message));
      readNext();
    });
  }
};

WebSocketClient::WebSocketClient(unsigned short port, const std::string& target, const std::string& origin)
    : impl_(std::make_unique<Impl>()) {
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  bool done = false;
  beast::error_code error;
  beast::get_lowest_layer(impl_->ws).async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port),
                                                   [&](beast::error_code ec) {
                                                     error = ec;
                                                     done = true;
                                                   });
  if (!runUntil(impl_->io, deadline, [&] { return done; }) || error)
    throw std::runtime_error("connect: " + error.message());
  beast::error_code ignored;  // as browsers do: small messages (acks, camera moves) go at once
  beast::get_lowest_layer(impl_->ws).socket().set_option(tcp::no_delay(true), ignored);
  impl_->ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& request) {
    if (!origin.empty()) request.set(http::field::origin, origin);
  }));
  websocket::response_type response;
  done = false;
  impl_->ws.async_handshake(response, "127.0.0.1:" + std::to_string(port), target, [&](beast::error_code ec) {
    error = ec;
    done = true;
  });
  if (!runUntil(impl_->io, deadline, [&] { return done; }) || error)
    throw std::runtime_error(error == websocket::error::upgrade_declined
                                 ? "handshake refused: " + std::to_string(response.result_int())
                                 : "handshake failed: " + error.message());
  impl_->readNext();
}

WebSocketClient::~WebSocketClient() = default;

void WebSocketClient::sendText(const std::string& text) {
  bool done = false;
  impl_->ws.text(true);
  impl_->ws.async_write(net::buffer(text), [&](beast::error_code, std::size_t) { done = true; });
  runUntil(impl_->io, Clock::now() + std::chrono::seconds(10), [&] { return done || impl_->failed; });
}

void WebSocketClient::sendBinary(const std::vector<std::uint8_t>& bytes) {
  bool done = false;
  impl_->ws.binary(true);
  impl_->ws.async_write(net::buffer(bytes), [&](beast::error_code, std::size_t) { done = true; });
  runUntil(impl_->io, Clock::now() + std::chrono::seconds(10), [&] { return done || impl_->failed; });
}

std::optional<Received> WebSocketClient::read(milliseconds timeout) {
  runUntil(impl_->io, Clock::now() + timeout, [&] { return !impl_->inbox.empty() || impl_->failed; });
  if (impl_->inbox.empty()) {
    closed_ = impl_->failed;
    return std::nullopt;
  }
  Received message = std::move(impl_->inbox.front());
  impl_->inbox.pop_front();
  return message;
}

std::string WebSocketClient::lastError() const { return impl_->error; }

std::optional<WholeFrame> WebSocketClient::nextFrame(milliseconds timeout, std::vector<std::string>* texts, bool ack) {
  const auto deadline = Clock::now() + timeout;
  WholeFrame frame;
  while (Clock::now() < deadline) {
    auto message = read(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
    if (!message) return std::nullopt;
    if (!message->binary) {
      if (texts) texts->push_back(message->text);
      continue;
    }
    const auto& header = message->frame.header;
    if (!frame.pieces.empty() && header["seq"] != frame.header["seq"]) frame.pieces.clear();  // a frame cut short
    frame.header = header;
    const auto count = header.value("pieces", 1);
    if (count > 0) frame.pieces.push_back(std::move(message->frame));
    if (static_cast<int>(frame.pieces.size()) < count) continue;
    if (ack) sendText(nlohmann::json{{"type", "ack"}, {"seq", frame.header["seq"]}}.dump());
    if (!frame.pieces.empty()) frame.image = frame.pieces.front().image;
    return frame;
  }
  return std::nullopt;
}

std::optional<nlohmann::json> WebSocketClient::nextText(const std::string& type, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    auto message = read(std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
    if (!message) return std::nullopt;
    if (message->binary) {
      sendText(nlohmann::json{{"type", "ack"}, {"seq", message->frame.header["seq"]}}.dump());
      continue;
    }
    auto json = nlohmann::json::parse(message->text);
    if (json.value("type", "") == type) return json;
  }
  return std::nullopt;
}

void WebSocketClient::close() {
  bool done = false;
  impl_->ws.async_close(websocket::close_code::normal, [&](beast::error_code) { done = true; });
  runUntil(impl_->io, Clock::now() + std::chrono::seconds(5), [&] { return done; });
}

int upgradeStatus(unsigned short port, const std::string& target, const std::string& origin) {
  try {
    WebSocketClient client(port, target, origin);
    return 0;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    const auto colon = what.rfind(": ");
    return colon == std::string::npos ? -1 : std::atoi(what.c_str() + colon + 2);
  }
}

}  // namespace vl3::serve::test

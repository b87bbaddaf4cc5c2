#include "server/http_front.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace dlcc::server {

namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kUnknown = static_cast<size_t>(-1);
// How long a lingering close reads and discards the rest of a request at most.
constexpr auto kLinger = std::chrono::seconds(3);

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    const auto x = static_cast<unsigned char>(a[k]), y = static_cast<unsigned char>(b[k]);
    if (std::tolower(x) != std::tolower(y)) return false;
  }
  return true;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

int MillisUntil(Clock::time_point when, Clock::time_point now) {
  if (when <= now) return 0;
  return static_cast<int>(std::min<int64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(when - now).count() + 1, 1 << 30));
}

void AddressOf(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage address{};
  socklen_t length = sizeof(address);
  auto* a = reinterpret_cast<sockaddr*>(&address);
  if ((peer ? getpeername(fd, a, &length) : getsockname(fd, a, &length)) != 0) return;
  char host[NI_MAXHOST];
  char service[NI_MAXSERV];
  if (getnameinfo(a, length, host, sizeof(host), service, sizeof(service),
                  NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(service);
  }
}

}  // namespace

// A connection between requests, receiving one, or being answered.
struct Connection {
  enum class State { kIdle, kReading, kDraining };
  int fd = -1;
  State state = State::kIdle;
  std::string buffer;       // received bytes; [offset, size) not yet consumed by cpp-httplib
  size_t offset = 0;
  size_t scanned = 0;       // where to look for the end of the headers next
  size_t request_end = kUnknown;  // absolute end of the current request in `buffer`
  bool close_after = false;       // a body of unknown length: no keep-alive after it
  int served = 0;
  Clock::time_point since;  // idle: since when; reading: first byte; draining: since when
  Clock::time_point last_byte;
};

// The stream cpp-httplib reads a request from and writes its answer to: the buffered bytes
// first, then the socket, never past the request's deadline.
class BufferedStream final : public httplib::Stream {
 public:
  BufferedStream(Connection& c, Clock::time_point deadline, int read_timeout_ms, int write_timeout_ms)
      : c_(c), deadline_(deadline), read_timeout_ms_(read_timeout_ms), write_timeout_ms_(write_timeout_ms) {}

  bool is_readable() const override {
    return c_.offset < c_.buffer.size() || WaitFor(POLLIN, ReadWaitMs());
  }
  bool is_writable() const override { return WaitFor(POLLOUT, write_timeout_ms_); }

  ssize_t read(char* ptr, size_t size) override {
    if (c_.offset >= c_.buffer.size()) {
      if (!WaitFor(POLLIN, ReadWaitMs())) return -1;
      char chunk[16 * 1024];
      ssize_t n;
      do {
        n = ::recv(c_.fd, chunk, sizeof(chunk), 0);
      } while (n < 0 && errno == EINTR);
      if (n <= 0) return n;
      c_.buffer.append(chunk, static_cast<size_t>(n));
    }
    const size_t n = std::min(size, c_.buffer.size() - c_.offset);
    std::memcpy(ptr, c_.buffer.data() + c_.offset, n);
    c_.offset += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n;
    do {
      n = ::send(c_.fd, ptr, size, MSG_NOSIGNAL);
    } while (n < 0 && errno == EINTR);
    return n;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { AddressOf(c_.fd, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { AddressOf(c_.fd, false, ip, port); }
  socket_t socket() const override { return c_.fd; }

 private:
  int ReadWaitMs() const {
    return std::min(read_timeout_ms_, MillisUntil(deadline_, Clock::now()));
  }
  bool WaitFor(short events, int timeout_ms) const {
    pollfd p{c_.fd, events, 0};
    int rc;
    do {
      rc = ::poll(&p, 1, timeout_ms);
    } while (rc < 0 && errno == EINTR);
    return rc > 0 && (p.revents & (events | POLLHUP | POLLERR)) != 0;
  }

  Connection& c_;
  const Clock::time_point deadline_;
  const int read_timeout_ms_, write_timeout_ms_;
};

class FrontServer::Front {
 public:
  Front(FrontServer& server, FrontLimits limits) : server_(server), limits_(limits) {
    wake_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  }
  ~Front() {
    Stop();
    if (wake_ >= 0) ::close(wake_);
  }

  // Hands a new (or kept-alive) connection to the reader.
  void Add(std::unique_ptr<Connection> c) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) {
        Close(*c);
        return;
      }
      if (!started_) Start();
      incoming_.push_back(std::move(c));
    }
    Wake();
  }

  void Stop() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_ && !started_) return;
      stopping_ = true;
    }
    Wake();
    ready_changed_.notify_all();
    if (reader_.joinable()) reader_.join();
    for (std::thread& t : workers_) {
      if (t.joinable()) t.join();
    }
    workers_.clear();
    const std::lock_guard<std::mutex> lock(mutex_);
    for (auto& c : incoming_) Close(*c);
    for (auto& c : ready_) Close(*c);
    incoming_.clear();
    ready_.clear();
    started_ = false;
  }

 private:
  // mutex_ held.
  void Start() {
    started_ = true;
    reader_ = std::thread([this] { ReadLoop(); });
    for (int k = 0; k < limits_.threads; ++k) workers_.emplace_back([this] { WorkLoop(); });
  }

  void Wake() {
    const uint64_t one = 1;
    if (wake_ >= 0) {
      [[maybe_unused]] const ssize_t n = ::write(wake_, &one, sizeof(one));
    }
  }

  static void Close(Connection& c) {
    if (c.fd >= 0) {
      ::shutdown(c.fd, SHUT_RDWR);
      ::close(c.fd);
      c.fd = -1;
    }
  }

  bool Stopping() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return stopping_;
  }

  // Whether the current request of `c` is complete enough to hand to a connection thread
  // (updates request_end and close_after).
  bool Complete(Connection& c) const {
    const std::string_view data(c.buffer);
    size_t end = kUnknown, body_start = 0;
    for (size_t k = std::max(c.scanned, c.offset); k < data.size(); ++k) {
      if (data[k] != '\n') continue;
      if (k + 1 < data.size() && data[k + 1] == '\n') {
        end = k + 1;
        body_start = k + 2;
        break;
      }
      if (k + 2 < data.size() && data[k + 1] == '\r' && data[k + 2] == '\n') {
        end = k + 1;
        body_start = k + 3;
        break;
      }
    }
    if (end == kUnknown) {
      c.request_end = kUnknown;
      c.scanned = data.size() >= 2 ? std::max(c.offset, data.size() - 2) : c.offset;
      if (data.size() - c.offset > limits_.max_header_bytes) {
        // Over any header limit: cpp-httplib answers 400 or 414, then the connection closes.
        c.request_end = kUnknown;
        return true;
      }
      return false;
    }
    std::optional<size_t> length;
    bool chunked = false, expect = false, bad_length = false;
    size_t line = data.find('\n', c.offset);
    while (line != kUnknown && line + 1 < end) {
      const size_t next = data.find('\n', line + 1);
      const std::string_view header = data.substr(line + 1, next - line - 1);
      line = next;
      const size_t colon = header.find(':');
      if (colon == std::string_view::npos) continue;
      const std::string_view name = Trim(header.substr(0, colon));
      const std::string_view value = Trim(header.substr(colon + 1));
      if (EqualsNoCase(name, "Content-Length") && !length) {
        size_t n = 0;
        bad_length = value.empty() || value.size() > 18;
        for (const char ch : value) {
          if (ch < '0' || ch > '9') bad_length = true;
          n = n * 10 + static_cast<size_t>(ch - '0');
        }
        if (!bad_length) length = n;
      } else if (EqualsNoCase(name, "Transfer-Encoding")) {
        chunked = true;
      } else if (EqualsNoCase(name, "Expect")) {
        expect = true;
      }
    }
    if (!length && !chunked && !bad_length) {
      // No Content-Length and no Transfer-Encoding: a request's body is then empty (RFC 9112
      // section 6.3), but cpp-httplib reads a POST's body until the connection closes, so a
      // bodiless `curl -X POST .../cancel` waited for the read timeout and got a 400. Say so.
      const std::string content_length = body_start - end == 2 ? "Content-Length: 0\r\n" : "Content-Length: 0\n";
      c.buffer.insert(end, content_length);
      body_start += content_length.size();
      length = 0;
    }
    const size_t body = length.value_or(0);
    c.request_end = body_start + body;
    if (chunked || bad_length) {
      // cpp-httplib reads (or refuses) the body itself, within the request deadline.
      c.request_end = kUnknown;
      c.close_after = true;
      return true;
    }
    // An early answer is coming (100 Continue, or 413 over max_body_bytes): hand over now.
    if (expect || body > server_.payload_max_length_) return true;
    return c.buffer.size() >= c.request_end;
  }

  void ToReady(std::unique_ptr<Connection> c) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      ready_.push_back(std::move(c));
    }
    ready_changed_.notify_one();
  }

  void ReadLoop() {
    std::vector<std::unique_ptr<Connection>> pending;
    std::vector<pollfd> fds;
    const auto keep_alive = std::chrono::seconds(server_.keep_alive_timeout_sec_);
    const auto read_timeout = std::chrono::seconds(server_.read_timeout_sec_) +
                              std::chrono::microseconds(server_.read_timeout_usec_);
    const auto request_timeout = std::chrono::seconds(limits_.request_timeout_s);
    for (;;) {
      std::vector<std::unique_ptr<Connection>> added;
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_) break;
        added.swap(incoming_);
      }
      const Clock::time_point now = Clock::now();
      for (auto& c : added) {
        if (c->state != Connection::State::kDraining) {
          c->state = c->offset < c->buffer.size() ? Connection::State::kReading : Connection::State::kIdle;
          c->since = c->last_byte = now;
          c->scanned = c->offset;
          c->close_after = false;
          if (c->state == Connection::State::kReading && Complete(*c)) {
            ToReady(std::move(c));
            continue;
          }
        }
        if (pending.size() >= static_cast<size_t>(limits_.max_connections)) {
          // Full: the connection that has waited longest goes.
          auto oldest = std::min_element(pending.begin(), pending.end(), [](const auto& a, const auto& b) {
            return a->since < b->since;
          });
          Close(**oldest);
          pending.erase(oldest);
        }
        pending.push_back(std::move(c));
      }

      // Over the memory budget: the connection with the most bytes buffered reads the rest of
      // its request on a connection thread.
      for (;;) {
        size_t total = 0;
        auto biggest = pending.end();
        for (auto it = pending.begin(); it != pending.end(); ++it) {
          total += (*it)->buffer.size();
          if ((*it)->state == Connection::State::kReading &&
              (biggest == pending.end() || (*it)->buffer.size() > (*biggest)->buffer.size())) {
            biggest = it;
          }
        }
        if (total <= limits_.max_buffered_bytes || biggest == pending.end()) break;
        std::unique_ptr<Connection> c = std::move(*biggest);
        pending.erase(biggest);
        if (c->request_end == kUnknown) c->close_after = true;  // headers not even complete
        ToReady(std::move(c));
      }

      // Deadlines: close what is past its own.
      Clock::time_point next = now + std::chrono::seconds(1);
      for (auto it = pending.begin(); it != pending.end();) {
        Connection& c = **it;
        Clock::time_point due;
        switch (c.state) {
          case Connection::State::kIdle: due = c.since + keep_alive; break;
          case Connection::State::kReading: due = std::min(c.last_byte + read_timeout, c.since + request_timeout); break;
          case Connection::State::kDraining: due = c.since + kLinger; break;
        }
        if (due <= now) {
          Close(c);
          it = pending.erase(it);
        } else {
          next = std::min(next, due);
          ++it;
        }
      }

      fds.clear();
      fds.push_back({wake_, POLLIN, 0});
      for (const auto& c : pending) fds.push_back({c->fd, POLLIN, 0});
      int rc = ::poll(fds.data(), fds.size(), MillisUntil(next, Clock::now()));
      if (rc < 0 && errno != EINTR) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (rc <= 0) continue;
      if (fds[0].revents != 0) {
        uint64_t count = 0;
        [[maybe_unused]] const ssize_t n = ::read(wake_, &count, sizeof(count));
      }
      // fds[k + 1] is pending[k]; collect the finished ones after the pass.
      std::vector<size_t> done;
      const Clock::time_point received = Clock::now();
      for (size_t k = 0; k < pending.size(); ++k) {
        if (fds[k + 1].revents == 0) continue;
        Connection& c = *pending[k];
        bool closed = false;
        for (;;) {
          char chunk[16 * 1024];
          const ssize_t n = ::recv(c.fd, chunk, sizeof(chunk), MSG_DONTWAIT);
          if (n > 0) {
            if (c.state != Connection::State::kDraining) {
              if (c.state == Connection::State::kIdle) {
                c.state = Connection::State::kReading;
                c.since = received;
              }
              c.last_byte = received;
              c.buffer.append(chunk, static_cast<size_t>(n));
              if (c.buffer.size() - c.offset > limits_.max_header_bytes + server_.payload_max_length_) break;
            }
            if (static_cast<size_t>(n) < sizeof(chunk)) break;
            continue;
          }
          if (n < 0 && (errno == EINTR)) continue;
          if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
          closed = true;  // EOF or an error
          break;
        }
        if (closed && c.state == Connection::State::kReading && Complete(c)) {
          c.close_after = true;  // sent its request, then closed its side: answer it, then close
          done.push_back(k);
        } else if (closed) {
          Close(c);
          done.push_back(k);
        } else if (c.state == Connection::State::kReading && Complete(c)) {
          done.push_back(k);
        }
      }
      for (auto k = done.rbegin(); k != done.rend(); ++k) {
        std::unique_ptr<Connection> c = std::move(pending[*k]);
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(*k));
        if (c->fd >= 0) ToReady(std::move(c));
      }
    }
    for (auto& c : pending) Close(*c);
  }

  void WorkLoop() {
    for (;;) {
      std::unique_ptr<Connection> c;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_changed_.wait(lock, [this] { return stopping_ || !ready_.empty(); });
        if (stopping_) return;
        c = std::move(ready_.front());
        ready_.pop_front();
      }
      Serve(std::move(c));
    }
  }

  void Serve(std::unique_ptr<Connection> c) {
    const auto read_ms = static_cast<int>(server_.read_timeout_sec_ * 1000 + server_.read_timeout_usec_ / 1000);
    const auto write_ms = static_cast<int>(server_.write_timeout_sec_ * 1000 + server_.write_timeout_usec_ / 1000);
    const Clock::time_point deadline = c->since + std::chrono::seconds(limits_.request_timeout_s);
    const bool running = server_.svr_sock_ != INVALID_SOCKET && !Stopping();
    const bool last = !running || c->close_after ||
                      static_cast<size_t>(c->served + 1) >= server_.keep_alive_max_count_;
    bool connection_closed = false;
    bool ok = false;
    {
      BufferedStream stream(*c, deadline, std::max(read_ms, 1), std::max(write_ms, 1));
      ok = server_.ProcessRequest(stream, last, connection_closed);
    }
    ++c->served;
    const bool whole = c->request_end != kUnknown && c->offset == c->request_end;
    if (ok && !connection_closed && !last && whole) {
      // Kept alive: what is left in the buffer is the start of the next request.
      c->buffer.erase(0, c->offset);
      c->offset = 0;
      c->request_end = kUnknown;
      c->state = Connection::State::kIdle;
      Add(std::move(c));
      return;
    }
    if (!ok || whole || c->fd < 0) {
      Close(*c);
      return;
    }
    // Answered without reading the whole request: stop writing, read and drop the rest for a
    // while so the client sees the answer, not a reset.
    ::shutdown(c->fd, SHUT_WR);
    c->buffer.clear();
    c->offset = 0;
    c->state = Connection::State::kDraining;
    c->since = Clock::now();
    Add(std::move(c));
  }

  FrontServer& server_;
  const FrontLimits limits_;
  int wake_ = -1;
  std::mutex mutex_;
  bool started_ = false, stopping_ = false;
  std::vector<std::unique_ptr<Connection>> incoming_;
  std::deque<std::unique_ptr<Connection>> ready_;
  std::condition_variable ready_changed_;
  std::thread reader_;
  std::vector<std::thread> workers_;
};

namespace {

// cpp-httplib's accept loop enqueues process_and_close_socket(sock) for every connection; it
// only hands the socket to the reader, so it runs inline. Shutting the queue down (when listen
// ends) stops the reader and the connection threads.
class InlineQueue final : public httplib::TaskQueue {
 public:
  explicit InlineQueue(FrontServer::Front& front) : front_(front) {}
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override { front_.Stop(); }

 private:
  FrontServer::Front& front_;
};

}  // namespace

FrontServer::FrontServer(FrontLimits limits) : front_(std::make_unique<Front>(*this, limits)) {
  new_task_queue = [this] { return new InlineQueue(*front_); };
}

FrontServer::~FrontServer() { front_->Stop(); }

bool FrontServer::process_and_close_socket(socket_t sock) {
  auto c = std::make_unique<Connection>();
  c->fd = sock;
  front_->Add(std::move(c));
  return true;
}

bool FrontServer::ProcessRequest(httplib::Stream& stream, bool close_connection, bool& connection_closed) {
  return process_request(stream, close_connection, connection_closed, nullptr);
}

}  // namespace dlcc::server

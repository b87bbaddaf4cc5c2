// dlccd's HTTP server: cpp-httplib parses and routes each request, but no connection thread is
// given to a connection before its whole request (headers, and a body of known length) has
// arrived. One reader thread polls every connection that is between requests or part-way
// through one, with three deadlines:
//   * keep_alive_timeout_s for the first byte of a request (a new or kept-alive connection),
//   * read_timeout_s between two bytes of a request,
//   * request_timeout_s for the whole request from its first byte (headers and body), so a
//     client that trickles a byte now and then (slow loris) is dropped too.
// Only complete requests go to the `threads` connection threads, which run cpp-httplib's
// request processing on the buffered bytes and write the answer; a kept-alive connection then
// goes back to the reader. Slow or stalled clients therefore cost a socket and a buffer, never a
// thread, and cannot keep /healthz or anyone else waiting. At most `max_connections` connections
// wait in the reader; beyond that the one that has waited longest is closed. The reader buffers
// at most `max_buffered_bytes` in all (see FrontLimits).
// A connection closed after an answer that did not read the whole request (413 on the
// Content-Length, 415 on a Content-Encoding, a malformed request) is half-closed and its
// remaining input read and thrown away for a few seconds ("lingering close"), so the client
// reads the answer instead of a connection reset.
// docs/SECURITY.md (denial of service) describes the design and the test that checks it.
#pragma once

#include <cstddef>
#include <memory>

#include <httplib.h>

namespace dlcc::server {

struct FrontLimits {
  int threads = 16;               // connection threads (each runs one request at a time)
  int request_timeout_s = 30;     // a whole request, from its first byte
  int max_connections = 512;      // connections waiting in the reader at most
  size_t max_header_bytes = 64 * 1024;  // buffered before handing over (cpp-httplib refuses)
  // Bytes the reader buffers for all its connections together; past it, the connection with
  // the most is handed to a connection thread, which reads the rest itself (within the
  // request's deadline).
  size_t max_buffered_bytes = 64 << 20;
};

class FrontServer : public httplib::Server {
 public:
  explicit FrontServer(FrontLimits limits);
  ~FrontServer() override;
  FrontServer(const FrontServer&) = delete;
  FrontServer& operator=(const FrontServer&) = delete;

  class Front;  // server/http_front.cc

 private:
  // Called by cpp-httplib's accept loop (through the inline task queue): hands the socket to
  // the reader and returns at once.
  bool process_and_close_socket(socket_t sock) override;
  friend class Front;
  // One buffered request on a connection thread.
  bool ProcessRequest(httplib::Stream& stream, bool close_connection, bool& connection_closed);

  std::unique_ptr<Front> front_;
};

}  // namespace dlcc::server

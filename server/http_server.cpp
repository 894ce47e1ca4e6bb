#include "http_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

namespace dot3::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

struct HttpServer::State {
    asio::io_context &ioc;
    Service &service;
    tcp::acceptor acceptor;
    bool loopback = false; ///< listening on a loopback address (the Host header is checked)
    std::atomic<int> connections{0};
    std::atomic<int> requests{0};
    std::atomic<bool> draining{false};
    /// Bytes of request bodies held by all sessions together, against --inflight-body-limit.
    std::atomic<std::size_t> body_bytes{0};
    /// How to close each open session if it is idle, for begin_drain().
    std::mutex sessions_mutex;
    std::map<std::uint64_t, std::function<void()>> idle_closers;
    std::uint64_t next_session = 0;

    State(asio::io_context &c, Service &s) : ioc(c), service(s), acceptor(asio::make_strand(c)) {}

    /// Reserves `n` more body bytes if the budget has them.
    bool take_body_bytes(std::size_t n) {
        const std::size_t limit = service.config().inflight_body_limit;
        std::size_t used = body_bytes.load();
        do {
            if (n > limit - used) {
                return false;
            }
        } while (!body_bytes.compare_exchange_weak(used, used + n));
        return true;
    }
};

namespace {

// The interim answer to `Expect: 100-continue` (RFC 9110 §10.1.1): the header passed every check,
// send the body.
constexpr std::string_view kContinue = "HTTP/1.1 100 Continue\r\n\r\n";

class HttpSession : public std::enable_shared_from_this<HttpSession> {
  public:
    HttpSession(tcp::socket &&socket, std::shared_ptr<HttpServer::State> state)
        : stream_(std::move(socket)), timer_(stream_.get_executor()), state_(std::move(state)),
          // A capped read buffer: Beast 1.74 would otherwise grow it without bound for chunk
          // extensions and trailers.
          buffer_(state_->service.config().header_limit + 64 * 1024) {
        state_->connections.fetch_add(1);
    }
    ~HttpSession() {
        release_body();
        if (answering_) {
            state_->requests.fetch_sub(1);
        }
        {
            std::lock_guard lock(state_->sessions_mutex);
            state_->idle_closers.erase(id_);
        }
        state_->connections.fetch_sub(1);
    }

    void run() {
        std::weak_ptr<HttpSession> weak = weak_from_this();
        {
            std::lock_guard lock(state_->sessions_mutex);
            id_ = state_->next_session++;
            state_->idle_closers[id_] = [weak] {
                if (auto self = weak.lock()) {
                    asio::post(self->stream_.get_executor(), [self] { self->close_if_idle(); });
                }
            };
        }
        asio::dispatch(stream_.get_executor(),
                       beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
    }

  private:
    enum class Phase { header, body, serving, writing, lingering, closed };

    // Read the header first: it alone may decide the answer (RFC 9110 §10.1.1), before the
    // client sends, and dot3d holds, a body.
    void do_read() {
        const Config &config = state_->service.config();
        if (kept_alive_ && state_->draining.load() && buffer_.size() == 0) {
            return close(); // shutting down: no next request on this connection
        }
        phase_ = Phase::header;
        head_ = false;
        linger_ = false;
        parser_.emplace();
        // Limits are set before every read, to prevent abuse.
        parser_->body_limit(config.body_limit);
        parser_->header_limit(static_cast<std::uint32_t>(config.header_limit));
        // The first request gets the request timeout; later ones wait up to the keep-alive idle
        // timeout for their first byte. Either way a whole request must arrive within it, so a
        // slow client cannot hold the connection.
        start_ = Clock::now();
        arm_timer(kept_alive_ ? config.idle_timeout : config.request_timeout);
        http::async_read_header(
            stream_, buffer_, *parser_,
            beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
    }

    void on_header(beast::error_code ec, std::size_t) {
        if (ec) {
            return fail(ec);
        }
        start_ = Clock::now(); // a kept-alive connection's idle wait is not the request's time
        const RequestHeader &header = parser_->get();
        head_ = header.method() == http::verb::head;
        if (auto refusal =
                state_->service.precheck(header, {state_->loopback, parser_->chunked()})) {
            return refuse(std::move(*refusal));
        }
        if (parser_->is_done()) {
            return serve();
        }
        phase_ = Phase::body;
        // A body of known length is reserved whole before it is read; a chunked one as it grows.
        if (auto length = parser_->content_length(); length && !take_body(*length)) {
            return refuse(busy());
        }
        const auto expect = header.find(http::field::expect);
        if (expect != header.end() && header.version() >= 11 &&
            beast::iequals(expect->value(), "100-continue") && buffer_.size() == 0) {
            return asio::async_write(
                stream_, asio::buffer(kContinue.data(), kContinue.size()),
                beast::bind_front_handler(&HttpSession::on_continue, shared_from_this()));
        }
        do_read_body();
    }

    void on_continue(beast::error_code ec, std::size_t) {
        if (ec) {
            return close();
        }
        do_read_body();
    }

    void do_read_body() {
        http::async_read_some(stream_, buffer_, *parser_,
                              beast::bind_front_handler(&HttpSession::on_body, shared_from_this()));
    }

    void on_body(beast::error_code ec, std::size_t) {
        if (ec) {
            return fail(ec);
        }
        if (parser_->chunked()) {
            const std::size_t size = parser_->get().body().size();
            if (size > reserved_ && !take_body(size - reserved_)) {
                return refuse(busy());
            }
        }
        if (!parser_->is_done()) {
            return do_read_body();
        }
        serve();
    }

    // The whole request is here: hand it to the service. The body's reservation is kept until
    // the answer is written, since the service holds the body (or its decoded job) until then.
    void serve() {
        timer_.cancel();
        phase_ = Phase::serving;
        Request request = parser_->release();
        const RequestHeader header = request.base(); // for the last catch: the request is moved
        state_->requests.fetch_add(1);
        auto self = shared_from_this();
        auto respond = [self](Response response) {
            asio::post(self->stream_.get_executor(), [self, r = std::move(response)]() mutable {
                self->answering_ = true; // counted as in progress until the write completes
                self->write(std::move(r));
            });
        };
        try {
            state_->service.handle(request, respond);
        } catch (const std::exception &e) {
            // The last catch: a surprise becomes a 500, never a dead server.
            respond(state_->service.answer_early(
                &header, error_response({ErrorCode::internal, e.what()}), start_));
        }
    }

    // The answer to a failed read, or nothing when the connection just ended or was cut.
    std::optional<Response> read_failure(beast::error_code ec) const {
        const Config &config = state_->service.config();
        if (ec == http::error::end_of_stream || (timed_out_ && !parser_->got_some())) {
            return std::nullopt;
        }
        if (timed_out_) {
            return error_response(
                {ServerCode::request_timeout, "the request did not arrive in time"}, 11, false);
        }
        if (ec == http::error::body_limit) {
            return error_response(
                {ServerCode::body_too_large, "the request body is over the limit of " +
                                                 std::to_string(config.body_limit) + " bytes"},
                11, false);
        }
        if (ec == http::error::header_limit) {
            return error_response(
                {ServerCode::header_too_large, "the request header is over the limit of " +
                                                   std::to_string(config.header_limit) + " bytes"},
                11, false);
        }
        if (ec == asio::error::operation_aborted || ec == asio::error::connection_reset ||
            ec == asio::error::eof) {
            return std::nullopt;
        }
        if (ec == http::error::bad_transfer_encoding) {
            return error_response({ServerCode::bad_transfer_encoding, ec.message()}, 11, false);
        }
        return error_response({ServerCode::malformed_http, ec.message()}, 11, false);
    }

    void fail(beast::error_code ec) {
        auto response = read_failure(ec);
        if (!response) {
            return close();
        }
        head_ = parser_->get().method() == http::verb::head;
        // Over the body limit, the client may still be sending: read and drop the rest so it
        // sees the answer rather than a reset.
        linger_ = ec == http::error::body_limit;
        const RequestHeader *header = parser_->got_some() ? &parser_->get() : nullptr;
        write(state_->service.answer_early(header, std::move(*response), start_));
    }

    // An answer decided before the body was read (or in the middle of it): the connection
    // closes after it, since the rest of the body is not read (or, with a Transfer-Encoding
    // refused, where it ends is not known).
    void refuse(Response response) {
        const RequestHeader &header = parser_->get();
        if (!parser_->is_done() || header.find(http::field::transfer_encoding) != header.end()) {
            linger_ = true;
            response.keep_alive(false);
        }
        write(state_->service.answer_early(&parser_->get(), std::move(response), start_));
    }

    // With Retry-After (the error table's): the bodies in flight will be done soon.
    Response busy() const {
        return error_response(
            {ServerCode::busy,
             "request bodies in flight are at dot3d's limit (--inflight-body-limit " +
                 std::to_string(state_->service.config().inflight_body_limit) +
                 " bytes); retry later"},
            parser_->get().version(), false);
    }

    bool take_body(std::size_t n) {
        if (!state_->take_body_bytes(n)) {
            return false;
        }
        reserved_ += n;
        return true;
    }

    void release_body() {
        state_->body_bytes.fetch_sub(reserved_);
        reserved_ = 0;
    }

    void write(Response response) {
        if (state_->draining.load()) {
            response.keep_alive(false);
        }
        if (head_) {
            // RFC 9110 §9.3.2: the GET's header, Content-Length included, and no body.
            response.body().clear();
        }
        phase_ = Phase::writing;
        response_ = std::make_shared<Response>(std::move(response));
        arm_timer(state_->service.config().request_timeout);
        http::async_write(stream_, *response_,
                          beast::bind_front_handler(&HttpSession::on_write, shared_from_this(),
                                                    response_->need_eof()));
    }

    void on_write(bool close_after, beast::error_code ec, std::size_t) {
        timer_.cancel();
        response_.reset();
        release_body();
        if (answering_) {
            answering_ = false;
            state_->requests.fetch_sub(1);
        }
        if (ec) {
            return close();
        }
        if (linger_) {
            return linger();
        }
        if (close_after) {
            return close();
        }
        kept_alive_ = true;
        do_read();
    }

    // After an answer to a request whose body was not read: stop sending, then read and drop
    // what the client still sends, so that closing with unread bytes does not reset the
    // connection before the client has read the answer (a client that writes its whole body
    // before reading would see only the reset). Until the client closes, pauses for a second
    // (a client that honoured Expect: 100-continue sends nothing) or the request timeout passes.
    void linger() {
        phase_ = Phase::lingering;
        beast::error_code ignored;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        discard_.resize(64 * 1024);
        linger_until_ = Clock::now() + state_->service.config().request_timeout;
        do_linger();
    }

    void do_linger() {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(linger_until_ - Clock::now());
        if (left.count() <= 0) {
            return close();
        }
        arm_timer(std::min<std::chrono::milliseconds>(left, std::chrono::seconds(1)));
        stream_.socket().async_read_some(
            asio::buffer(discard_),
            beast::bind_front_handler(&HttpSession::on_linger, shared_from_this()));
    }

    void on_linger(beast::error_code ec, std::size_t) {
        if (ec) {
            return close();
        }
        do_linger();
    }

    // Graceful shutdown: a kept-alive connection waiting for its next request, with no byte of it
    // here, is closed; any other goes on to its answer.
    void close_if_idle() {
        if (phase_ == Phase::header && kept_alive_ && parser_ && !parser_->got_some() &&
            buffer_.size() == 0) {
            close();
        }
    }

    void arm_timer(std::chrono::milliseconds after) {
        timed_out_ = false;
        timer_.expires_after(after);
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) {
                self->timed_out_ = true;
                beast::error_code ignored;
                self->stream_.socket().cancel(ignored);
            }
        });
    }

    void close() {
        phase_ = Phase::closed;
        timer_.cancel();
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
        stream_.socket().close(ec);
    }

    beast::tcp_stream stream_;
    asio::steady_timer timer_;
    std::shared_ptr<HttpServer::State> state_;
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
    std::shared_ptr<Response> response_;
    std::vector<char> discard_;
    std::uint64_t id_ = 0;
    Clock::time_point start_;
    Clock::time_point linger_until_;
    std::size_t reserved_ = 0; ///< body bytes this session holds of the in-flight budget
    Phase phase_ = Phase::header;
    bool kept_alive_ = false; ///< reading a later request of a kept-alive connection
    bool head_ = false;       ///< the request is HEAD: its answer has no body
    bool linger_ = false;     ///< the body was not read: drain the connection after the answer
    bool timed_out_ = false;
    bool answering_ = false;
};

void do_accept(const std::shared_ptr<HttpServer::State> &state) {
    state->acceptor.async_accept(
        asio::make_strand(state->ioc), [state](beast::error_code ec, tcp::socket socket) {
            if (ec == asio::error::operation_aborted || !state->acceptor.is_open() ||
                state->draining.load()) {
                return;
            }
            if (!ec) {
                if (state->connections.load() >= state->service.config().max_connections) {
                    beast::error_code ignored;
                    socket.close(ignored); // over the connection limit
                } else {
                    std::make_shared<HttpSession>(std::move(socket), state)->run();
                }
            }
            do_accept(state);
        });
}

} // namespace

HttpServer::HttpServer(asio::io_context &ioc, Service &service)
    : state_(std::make_shared<State>(ioc, service)) {}
HttpServer::~HttpServer() = default;

Status HttpServer::start() {
    const Config &config = state_->service.config();
    beast::error_code ec;
    const auto address = asio::ip::make_address(config.host, ec);
    if (ec) {
        return Error{ErrorCode::invalid_argument,
                     "--listen: '" + config.host + "' is not an IP address"};
    }
    state_->loopback = address.is_loopback();
    const tcp::endpoint endpoint{address, config.port};
    auto &a = state_->acceptor;
    a.open(endpoint.protocol(), ec);
    if (!ec) {
        a.set_option(asio::socket_base::reuse_address(true), ec);
    }
    if (!ec) {
        a.bind(endpoint, ec);
    }
    if (!ec) {
        a.listen(asio::socket_base::max_listen_connections, ec);
    }
    if (ec) {
        return Error{ErrorCode::io_failed, "cannot listen on " + config.host + ":" +
                                               std::to_string(config.port) + ": " + ec.message()};
    }
    do_accept(state_);
    return Ok{};
}

unsigned short HttpServer::port() const {
    beast::error_code ec;
    return state_->acceptor.local_endpoint(ec).port();
}

void HttpServer::begin_drain() {
    state_->draining.store(true);
    asio::post(state_->acceptor.get_executor(), [s = state_] {
        beast::error_code ec;
        s->acceptor.close(ec);
    });
    // Copied out first: a closer may drop the last reference to its session, whose destructor
    // takes the mutex.
    std::vector<std::function<void()>> closers;
    {
        std::lock_guard lock(state_->sessions_mutex);
        for (const auto &[id, closer] : state_->idle_closers) {
            closers.push_back(closer);
        }
    }
    for (const auto &closer : closers) {
        closer();
    }
}

int HttpServer::connections() const {
    return state_->connections.load();
}
int HttpServer::requests_in_progress() const {
    return state_->requests.load();
}

} // namespace dot3::server

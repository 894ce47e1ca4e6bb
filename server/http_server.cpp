#include "http_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <cstdio>
#include <optional>

namespace dot3::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;

struct HttpServer::State {
    asio::io_context &ioc;
    Service &service;
    tcp::acceptor acceptor;
    std::atomic<int> connections{0};
    std::atomic<int> requests{0};

    State(asio::io_context &c, Service &s) : ioc(c), service(s), acceptor(asio::make_strand(c)) {}
};

namespace {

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
        if (answering_) {
            state_->requests.fetch_sub(1);
        }
        state_->connections.fetch_sub(1);
    }

    void run() {
        asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
    }

  private:
    void do_read() {
        const Config &config = state_->service.config();
        parser_.emplace();
        // Limits are set before every read, to prevent abuse.
        parser_->body_limit(config.body_limit);
        parser_->header_limit(static_cast<std::uint32_t>(config.header_limit));
        // The first request gets the request timeout; later ones wait up to the keep-alive idle
        // timeout for their first byte. Either way a whole request must arrive within it, so a
        // slow client cannot hold the connection.
        arm_timer(first_ ? config.request_timeout : config.idle_timeout);
        first_ = false;
        http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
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

    void on_read(beast::error_code ec, std::size_t) {
        timer_.cancel();
        if (ec == http::error::end_of_stream || (timed_out_ && parser_->got_some() == false)) {
            return close();
        }
        if (timed_out_) {
            return send_error(http::status::request_timeout, "request_timeout",
                              "the request did not arrive in time");
        }
        if (ec == http::error::body_limit) {
            return send_error(http::status::payload_too_large, "body_too_large",
                              "the request body is over the limit of " +
                                  std::to_string(state_->service.config().body_limit) + " bytes");
        }
        if (ec == http::error::header_limit) {
            return send_error(http::status::request_header_fields_too_large, "header_too_large",
                              "the request header is over the limit of " +
                                  std::to_string(state_->service.config().header_limit) + " bytes");
        }
        if (ec == asio::error::operation_aborted || ec == asio::error::connection_reset ||
            ec == asio::error::eof) {
            return close();
        }
        if (ec) {
            return send_error(http::status::bad_request, "malformed_http", ec.message());
        }
        Request request = parser_->release();
        state_->requests.fetch_add(1);
        auto self = shared_from_this();
        auto respond = [self](Response response) {
            asio::post(self->stream_.get_executor(), [self, r = std::move(response)]() mutable {
                self->answering_ = true; // counted as in progress until the write completes
                self->write(std::move(r));
            });
        };
        try {
            state_->service.handle(std::move(request), respond);
        } catch (const std::exception &e) {
            // The last catch: a surprise becomes a 500, never a dead server.
            respond(error_response(http::status::internal_server_error, "internal", e.what()));
        }
    }

    void send_error(http::status status, const char *code, const std::string &message) {
        write(error_response(status, code, message, 11, false));
    }

    void write(Response response) {
        if (state_->service.shutting_down()) {
            response.keep_alive(false);
        }
        response_ = std::make_shared<Response>(std::move(response));
        arm_timer(state_->service.config().request_timeout);
        http::async_write(stream_, *response_,
                          beast::bind_front_handler(&HttpSession::on_write, shared_from_this(),
                                                    response_->need_eof()));
    }

    void on_write(bool close_after, beast::error_code ec, std::size_t) {
        timer_.cancel();
        response_.reset();
        if (answering_) {
            answering_ = false;
            state_->requests.fetch_sub(1);
        }
        if (ec || close_after) {
            return close();
        }
        do_read();
    }

    void close() {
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
    bool first_ = true;
    bool timed_out_ = false;
    bool answering_ = false;
};

void do_accept(std::shared_ptr<HttpServer::State> state) {
    state->acceptor.async_accept(asio::make_strand(state->ioc), [state](beast::error_code ec, tcp::socket socket) {
        if (ec == asio::error::operation_aborted || !state->acceptor.is_open()) {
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

HttpServer::HttpServer(asio::io_context &ioc, Service &service) : state_(std::make_shared<State>(ioc, service)) {}
HttpServer::~HttpServer() = default;

Status HttpServer::start() {
    const Config &config = state_->service.config();
    beast::error_code ec;
    const auto address = asio::ip::make_address(config.host, ec);
    if (ec) {
        return Error{ErrorCode::invalid_argument, "--listen: '" + config.host + "' is not an IP address"};
    }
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
        return Error{ErrorCode::io_failed, "cannot listen on " + config.host + ":" + std::to_string(config.port) +
                                               ": " + ec.message()};
    }
    do_accept(state_);
    return Ok{};
}

unsigned short HttpServer::port() const {
    beast::error_code ec;
    return state_->acceptor.local_endpoint(ec).port();
}

void HttpServer::stop_accepting() {
    asio::post(state_->acceptor.get_executor(), [s = state_] {
        beast::error_code ec;
        s->acceptor.close(ec);
    });
}

int HttpServer::connections() const { return state_->connections.load(); }
int HttpServer::requests_in_progress() const { return state_->requests.load(); }

} // namespace dot3::server

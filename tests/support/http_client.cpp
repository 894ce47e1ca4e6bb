#include "http_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <arpa/inet.h>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <netinet/in.h>
#include <poll.h>
#include <sstream>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace dot3::test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

HttpResult http_request(unsigned short port, const std::string &method, const std::string &target,
                        const std::string &body, const std::string &content_type,
                        const std::map<std::string, std::string> &headers,
                        std::chrono::milliseconds timeout) {
    HttpResult out;
    try {
        asio::io_context ioc;
        beast::tcp_stream stream(ioc);
        stream.expires_after(timeout);
        stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
        http::request<http::string_body> req{http::string_to_verb(method), target, 11};
        req.set(http::field::host, "127.0.0.1");
        if (!content_type.empty()) {
            req.set(http::field::content_type, content_type);
        }
        for (const auto &[k, v] : headers) {
            req.set(k, v);
        }
        req.body() = body;
        req.prepare_payload();
        http::write(stream, req);
        beast::flat_buffer buffer;
        http::response_parser<http::string_body> parser;
        parser.body_limit(1u << 30);
        parser.skip(method == "HEAD"); // a HEAD answer's Content-Length has no body after it
        http::read(stream, buffer, parser);
        auto res = parser.release();
        out.status = res.result_int();
        out.body = std::move(res.body());
        for (const auto &field : res) {
            std::string name(field.name_string());
            for (auto &ch : name) {
                ch = char(std::tolower(static_cast<unsigned char>(ch)));
            }
            out.headers[name] = std::string(field.value());
        }
        beast::error_code ec;
        stream.socket().shutdown(tcp::socket::shutdown_both, ec);
    } catch (const std::exception &e) {
        out.error = e.what();
    }
    return out;
}

RawConnection::RawConnection(unsigned short port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd_ >= 0 && ::connect(fd_, reinterpret_cast<sockaddr *>(&addr), sizeof addr) != 0) {
        ::close(fd_);
        fd_ = -1;
    }
}

RawConnection::~RawConnection() {
    if (fd_ >= 0) {
        ::close(fd_);
    }
}

bool RawConnection::send(const std::string &bytes) {
    std::size_t sent = 0;
    while (fd_ >= 0 && sent < bytes.size()) {
        const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
        if (n <= 0) {
            return false;
        }
        sent += std::size_t(n);
    }
    return fd_ >= 0;
}

bool RawConnection::read_some(std::chrono::steady_clock::time_point until) {
    if (fd_ < 0 || closed_) {
        return false;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
        return false;
    }
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, int(left.count())) <= 0) {
        return false;
    }
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
        closed_ = true;
        return false;
    }
    pending_.append(buf, std::size_t(n));
    return true;
}

std::string RawConnection::read_until(const std::string &marker,
                                      std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (pending_.find(marker) == std::string::npos && read_some(until)) {
    }
    return pending_;
}

std::string RawConnection::read_to_close(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (read_some(until)) {
    }
    return pending_;
}

RawResponse parse_response(const std::string &bytes, bool head) {
    RawResponse r;
    const auto end = bytes.find("\r\n\r\n");
    if (end == std::string::npos || bytes.compare(0, 7, "HTTP/1.") != 0) {
        return r;
    }
    std::istringstream lines(bytes.substr(0, end));
    std::string line;
    std::getline(lines, line);
    const int status = std::atoi(line.c_str() + 9);
    while (std::getline(lines, line)) {
        const auto colon = line.find(':');
        if (colon == std::string::npos) {
            continue;
        }
        std::string name = line.substr(0, colon);
        for (auto &ch : name) {
            ch = char(std::tolower(static_cast<unsigned char>(ch)));
        }
        std::string value = line.substr(colon + 1);
        while (!value.empty() && (value.front() == ' '))
            value.erase(0, 1);
        while (!value.empty() && (value.back() == '\r' || value.back() == ' '))
            value.pop_back();
        r.headers[name] = value;
    }
    std::size_t length = 0;
    if (!head && status >= 200 && status != 204 && status != 304 &&
        r.headers.count("content-length")) {
        length = std::stoul(r.headers["content-length"]);
    }
    if (bytes.size() < end + 4 + length) {
        return RawResponse{};
    }
    r.status = status;
    r.body = bytes.substr(end + 4, length);
    r.size = end + 4 + length;
    return r;
}

unsigned short free_port() {
    asio::io_context ioc;
    tcp::acceptor a(ioc, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    return a.local_endpoint().port();
}

ServerProcess::ServerProcess(const std::vector<std::string> &flags,
                             const std::vector<std::string> &env) {
    for (int attempt = 0; attempt < 5 && port_ == 0; ++attempt) {
        const unsigned short port = free_port();
        char path[] = "/tmp/dot3d-test-log-XXXXXX";
        const int fd = mkstemp(path);
        log_path_ = path;
        std::vector<std::string> args = {DOT3D_BIN, "--listen",
                                         "127.0.0.1:" + std::to_string(port)};
        for (std::string f : flags) {
            if (const auto at = f.find("{port}"); at != std::string::npos) {
                f.replace(at, 6, std::to_string(port));
            }
            args.push_back(f);
        }
        pid_ = fork();
        if (pid_ == 0) {
            dup2(fd, 2);
            dup2(fd, 1);
            for (const auto &e : env) {
                putenv(strdup(e.c_str()));
            }
            std::vector<char *> argv;
            argv.reserve(args.size() + 1);
            for (auto &a : args) {
                argv.push_back(a.data());
            }
            argv.push_back(nullptr);
            execv(argv[0], argv.data());
            _exit(127);
        }
        close(fd);
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
        while (std::chrono::steady_clock::now() < until) {
            int status = 0;
            if (waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                break; // exited: port taken, or a bad flag
            }
            auto r = http_request(port, "GET", "/healthz", "", "", {}, std::chrono::seconds(2));
            if (r.status == 200) {
                port_ = port;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
}

ServerProcess::~ServerProcess() {
    if (pid_ > 0) {
        kill(pid_, SIGKILL);
        int status = 0;
        waitpid(pid_, &status, 0);
    }
    if (!log_path_.empty()) {
        unlink(log_path_.c_str());
    }
}

bool ServerProcess::wait_ready(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        if (http_request(port_, "GET", "/readyz").status == 200) {
            return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
}

void ServerProcess::signal(int sig) {
    if (pid_ > 0) {
        kill(pid_, sig);
    }
}

int ServerProcess::wait_exit(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0 && std::chrono::steady_clock::now() < until) {
        int status = 0;
        if (waitpid(pid_, &status, WNOHANG) == pid_) {
            pid_ = -1;
            if (WIFEXITED(status)) {
                return WEXITSTATUS(status);
            }
            return 128 + WTERMSIG(status);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
}

std::string ServerProcess::log() const {
    std::ifstream in(log_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

} // namespace dot3::test

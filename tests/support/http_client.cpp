#include "http_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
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
                        const std::map<std::string, std::string> &headers, std::chrono::milliseconds timeout) {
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

unsigned short free_port() {
    asio::io_context ioc;
    tcp::acceptor a(ioc, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    return a.local_endpoint().port();
}

ServerProcess::ServerProcess(std::vector<std::string> flags, std::vector<std::string> env) {
    for (int attempt = 0; attempt < 5 && port_ == 0; ++attempt) {
        const unsigned short port = free_port();
        char path[] = "/tmp/dot3d-test-log-XXXXXX";
        const int fd = mkstemp(path);
        log_path_ = path;
        std::vector<std::string> args = {DOT3D_BIN, "--listen", "127.0.0.1:" + std::to_string(port)};
        args.insert(args.end(), flags.begin(), flags.end());
        pid_ = fork();
        if (pid_ == 0) {
            dup2(fd, 2);
            dup2(fd, 1);
            for (const auto &e : env) {
                putenv(strdup(e.c_str()));
            }
            std::vector<char *> argv;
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

// dot3d: the dot3 rendering service.

#include "config.hpp"
#include "http_server.hpp"
#include "service.hpp"

#include "dot3/process.hpp"
#include "dot3/render.hpp"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

namespace {

void log_line(const nlohmann::json &fields) {
    std::cerr << fields.dump() << std::endl;
}

} // namespace

static int run(int argc, char **argv) {
    dot3::configure_process_allocator();
    std::signal(SIGPIPE, SIG_IGN);
    using namespace dot3::server;

    auto parsed = parse_config(std::vector<std::string>(argv + 1, argv + argc));
    if (!parsed) {
        std::cerr << "dot3d: " << parsed.error().message << "\n";
        return 2;
    }
    if (parsed->help_requested) {
        std::cout << config_help();
        return 0;
    }
    const Config config = parsed->config;
    // Shading pbr's default light, prefiltered in the background while dot3d opens its assets
    // and starts listening, so that the first pbr render does not pay for it (one that comes
    // sooner waits for this same computation).
    dot3::warm_neutral_environment();

    boost::asio::io_context ioc{config.io_threads};
    // Sessions waiting for a worker's answer have no pending I/O: without this guard, run() would
    // return once the acceptor closes at shutdown, and answers posted after that would be lost.
    auto work_guard = boost::asio::make_work_guard(ioc);
    Service service(config);
    if (auto s = service.open_assets(); !s) {
        std::cerr << "dot3d: " << s.error().message << "\n";
        return 2;
    }
    HttpServer server(ioc, service);
    if (auto s = server.start(); !s) {
        std::cerr << "dot3d: " << s.error().message << "\n";
        return 2;
    }
    log_line({{"event", "listening"},
              {"host", config.host},
              {"port", server.port()},
              {"workers", config.workers},
              {"queue", config.queue}});

    // Graceful shutdown: stop accepting and close idle kept-alive connections; every connection
    // already accepted finishes reading its request, which is rendered and answered (with
    // Connection: close), up to the drain deadline. Then the workers finish what is still queued
    // (async jobs), the last answers are written, and dot3d stops.
    std::thread drainer;
    boost::asio::signal_set signals(ioc, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code &ec, int signal_number) {
        if (ec) {
            return;
        }
        log_line({{"event", "shutting_down"}, {"signal", signal_number}});
        service.begin_shutdown();
        server.begin_drain();
        drainer = std::thread([&] {
            const auto deadline = std::chrono::steady_clock::now() + config.drain_timeout;
            while (server.connections() > 0 && std::chrono::steady_clock::now() < deadline) {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
            service.pool().shutdown(deadline);
            // Answers handed to sessions still have to be written.
            const auto write_deadline = std::chrono::steady_clock::now() + config.request_timeout;
            while (server.requests_in_progress() > 0 &&
                   std::chrono::steady_clock::now() < write_deadline) {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            ioc.stop();
        });
    });

    std::vector<std::thread> io_threads;
    for (int i = 1; i < config.io_threads; ++i) {
        io_threads.emplace_back([&] { ioc.run(); });
    }
    ioc.run();
    for (auto &t : io_threads) {
        t.join();
    }
    if (drainer.joinable()) {
        drainer.join();
    }
    log_line({{"event", "stopped"}});
    return 0;
}

int main(int argc, char **argv) {
    // The last catch: an exception that escapes is reported, never a silent std::terminate.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "dot3d: internal error: %s\n", e.what());
    } catch (...) {
        std::fprintf(stderr, "dot3d: internal error\n");
    }
    return 1;
}

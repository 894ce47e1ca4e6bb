// dot3: the command-line client (render, tangents, lint, diff, batch, info).

#include "commands.hpp"

#include "dot3/process.hpp"

#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char **argv) {
    dot3::configure_process_allocator();
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        std::cout << dot3::client::usage();
        return args.empty() ? 2 : 0;
    }
    const std::string command = args[0];
    args.erase(args.begin());
    // The last catch: whatever escapes a command is reported, never an abort (exit 134).
    try {
        return dot3::client::run_command(command, args);
    } catch (const std::exception &e) {
        std::cerr << "dot3 " << command << ": " << e.what() << "\n";
    } catch (...) {
        std::cerr << "dot3 " << command << ": unexpected failure\n";
    }
    return dot3::client::kExitUsage;
}

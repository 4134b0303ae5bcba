// gouge-scene: reads a scene the way gouge-server does and prints it, without
// preparing anything. Tools that build scenes (the sweep runner) use it to
// validate a scene with the server's own rules and to get its resolved form.
//   gouge-scene NAME|FILE|-            resolved scene (stable, nondimensional JSON)
//   gouge-scene --source NAME|FILE|-   the scene as written (a built-in's text)
// Exit status 0 on success; 2 with the refusal on stderr (key, value, rule)
// and as JSON on stdout.
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/scene/scene.h"
#include "io/packing_cache.h"

namespace {
const char* kUsage =
    "usage: gouge-scene [--source] NAME|FILE|-   or   gouge-scene --version\n"
    "  prints the resolved scene as JSON (nondimensional, every key), or with\n"
    "  --source the scene text as written; '-' reads the scene from stdin\n";

std::string read_stdin() {
    return std::string(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
}
// The refusal, for people on stderr and for programs as one JSON line on
// stdout: {"error": message, "key": the scene key it names, or ""}.
void refuse(const std::string& message, const std::string& key) {
    std::cerr << "gouge-scene: " << message << "\n";
    std::cout << nlohmann::json{{"error", message}, {"key", key}}.dump() << "\n";
}
}  // namespace

int main(int argc, char** argv) {
    bool source = false;
    std::string argument;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--source") {
            source = true;
        } else if (a == "--version") {
            std::cout << GOUGE_VERSION << "\n";
            return 0;
        } else if (a == "-h" || a == "--help") {
            std::cout << kUsage;
            return 0;
        } else if (argument.empty()) {
            argument = a;
        } else {
            std::cerr << "gouge-scene: unexpected argument '" << a << "'\n" << kUsage;
            return 2;
        }
    }
    if (argument.empty()) {
        std::cerr << kUsage;
        return 2;
    }
    try {
        if (argument == "-") {
            const std::string text = read_stdin();
            std::cout << (source ? text : gouge::scene_to_json(gouge::parse_scene(text))) << "\n";
            return 0;
        }
        if (source) {
            if (auto text = gouge::builtin_scene_json(argument)) {
                std::cout << *text << "\n";
                return 0;
            }
        }
        const gouge::Scene scene = gouge::scene_from_argument(argument);
        if (source) {
            std::ifstream in(argument);
            std::cout << in.rdbuf() << "\n";
        } else {
            std::cout << gouge::scene_to_json(scene) << "\n";
        }
    } catch (const gouge::SceneError& e) {
        refuse(e.what(), e.key());
        return 2;
    } catch (const std::exception& e) {
        refuse(e.what(), "");
        return 2;
    }
    return 0;
}

#pragma once
// Wall-clock time spent in each named stage of World::step(). The fluid step
// of a coupled pore fluid runs beside the contact pass (Coupling::prepare)
// and is timed within `contacts`; `fluid` is the fluid's forces on the grains.
#include <array>
#include <chrono>

namespace gouge {

enum class Stage { neighbours = 0, contacts, fluid, walls, integrate, count };

inline const char* stage_name(Stage s) {
    static const char* names[] = {"neighbours", "contacts", "fluid", "walls", "integrate"};
    return names[static_cast<int>(s)];
}

class StageTimer {
public:
    using Clock = std::chrono::steady_clock;

    // Measures the time from construction to destruction into one stage.
    class Scope {
    public:
        Scope(StageTimer& t, Stage s) : timer_(t), stage_(s), start_(Clock::now()) {}
        ~Scope() { timer_.add(stage_, std::chrono::duration<double>(Clock::now() - start_).count()); }
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;

    private:
        StageTimer& timer_;
        Stage stage_;
        Clock::time_point start_;
    };

    void add(Stage s, double seconds) {
        seconds_[static_cast<int>(s)] += seconds;
        ++calls_[static_cast<int>(s)];
    }
    double seconds(Stage s) const { return seconds_[static_cast<int>(s)]; }
    long calls(Stage s) const { return calls_[static_cast<int>(s)]; }
    double total() const {
        double sum = 0;
        for (double s : seconds_) sum += s;
        return sum;
    }
    void reset() { *this = StageTimer(); }

private:
    std::array<double, static_cast<int>(Stage::count)> seconds_{};
    std::array<long, static_cast<int>(Stage::count)> calls_{};
};

}  // namespace gouge

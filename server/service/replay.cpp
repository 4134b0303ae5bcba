#include "service/replay.h"

#include <google/protobuf/util/json_util.h>

#include <cstring>
#include <stdexcept>

#include "service/protocol.h"

namespace gouge::service {

void replay_journal(Processor& processor, const std::vector<JournalRow>& journal, long final_step) {
    for (const JournalRow& row : journal) {
        if (row.command != "set_load" && row.command != "restore") continue;
        while (processor.world().step_count() < row.step) processor.advance();
        v1::Request request;
        if (!google::protobuf::util::JsonStringToMessage(row.request, &request).ok())
            throw std::runtime_error("journal row at step " + std::to_string(row.step) +
                                     " is not a request: " + row.request);
        const v1::Reply reply = processor.handle(request);
        if (!reply.ok())
            throw std::runtime_error("journal row at step " + std::to_string(row.step) +
                                     " was refused on replay: " + reply.error().message());
    }
    while (processor.world().step_count() < final_step) processor.advance();
}

namespace {
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool changes_the_simulation(const JournalRow& row) {
    return row.command == "set_load" || row.command == "restore";
}

std::string hex(std::uint64_t v) {
    char text[19];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
    return text;
}
}  // namespace

ReplayCheck replay_and_check(Processor& processor, const std::vector<Observables>& series,
                             const std::vector<JournalRow>& journal,
                             const std::vector<HashRow>& hashes) {
    ReplayCheck check;
    const auto columns = series_columns();
    std::size_t r = 0, h = 0;
    auto advance_to = [&](long step, const std::string& what) {
        if (processor.world().step_count() > step) {
            check.problem = what + " at step " + std::to_string(step) + " lies before the replay's step " +
                            std::to_string(processor.world().step_count());
            return false;
        }
        while (processor.world().step_count() < step) processor.advance();
        return true;
    };
    // Series rows [r, end): stepped to, compared, and the hash at each.
    auto check_rows = [&](std::size_t end) {
        for (; r < end && r < series.size(); ++r) {
            const Observables& want = series[r];
            if (!advance_to(want.step, "series row " + std::to_string(r))) return false;
            if (h < hashes.size() && hashes[h].step == want.step) {
                const std::uint64_t got = processor.world().state_hash();
                if (got != hashes[h].state_hash) {
                    check.problem = "state hash at step " + std::to_string(want.step) + " is " +
                                    hex(hashes[h].state_hash) + " in the file, " + hex(got) +
                                    " on replay";
                    return false;
                }
                ++h, ++check.hashes;
            }
            const Observables got = observe(processor.world());
            for (const auto& [name, member] : columns)
                if (!same_bits(got.*member, want.*member)) {
                    check.problem = "series row " + std::to_string(r) + " (step " +
                                    std::to_string(want.step) + "): " + name + " is " +
                                    number_text(want.*member) + " in the file, " +
                                    number_text(got.*member) + " on replay";
                    return false;
                }
            ++check.rows;
        }
        return true;
    };
    for (const JournalRow& row : journal) {
        // Where the row falls among the series rows; without the column, the
        // rows recorded before its step (true of a run without restores).
        std::size_t place = row.series_rows >= 0 ? static_cast<std::size_t>(row.series_rows) : 0;
        if (row.series_rows < 0)
            while (place < series.size() && series[place].step <= row.step) ++place;
        if (!check_rows(place)) return check;
        if (!changes_the_simulation(row)) continue;
        if (!advance_to(row.step, "journal row " + row.command)) return check;
        v1::Request request;
        if (!google::protobuf::util::JsonStringToMessage(row.request, &request).ok()) {
            check.problem = "journal row at step " + std::to_string(row.step) + " is not a request: " + row.request;
            return check;
        }
        const v1::Reply reply = processor.handle(request);
        if (!reply.ok()) {
            check.problem = "journal row " + row.command + " at step " + std::to_string(row.step) +
                            " was refused on replay: " + reply.error().message();
            return check;
        }
        if (row.command == "restore") {
            ++check.restores;
            if (row.state_hash != 0 && reply.restore().state_hash() != row.state_hash) {
                check.problem = "checkpoint " + request.restore().path() +
                                " has changed since the run restored it at step " +
                                std::to_string(row.step) + " (state hash " + hex(row.state_hash) +
                                " then, " + hex(reply.restore().state_hash()) + " now)";
                return check;
            }
        }
    }
    check_rows(series.size());
    return check;
}

}  // namespace gouge::service

#include "service/replay.h"

#include <google/protobuf/util/json_util.h>

#include <stdexcept>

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

}  // namespace gouge::service

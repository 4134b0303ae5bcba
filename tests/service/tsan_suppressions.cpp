// ThreadSanitizer's view of libzmq. libzmq is not built with TSan, so it
// cannot see the lock-free queues (and their atomics) by which libzmq hands
// a message from the thread that sends it to its I/O thread, and reports
// every message as a race. Those reports are only libzmq's memory, touched
// inside libzmq; races between the server's own threads (the query board,
// the simulation thread's queue, the peer count) are on data libzmq never
// sees, and are still reported.
extern "C" const char* __tsan_default_suppressions() {
    return "called_from_lib:libzmq.so.5\n"
           "race:libzmq.so.5\n";
}

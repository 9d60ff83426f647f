# base/: the lock-free queue (label lcm: it carries the telemetry to LCM).
lqdg_add_test(test_spsc_queue SOURCES test_spsc_queue.cpp LIBS Threads::Threads LABELS lcm)

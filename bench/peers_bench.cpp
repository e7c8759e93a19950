// Network peers: libtorch, OpenCV DNN, hbeo reference and XNNPACK backends.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();

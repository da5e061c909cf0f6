#pragma once
// AOS_HOT_LOOPS compiles a function twice, for AVX2 and for the x86-64 baseline (SSE2), and
// the loader picks the clone the CPU runs (GCC and clang target_clones, an ifunc). The
// detector's per-pixel loops are written to vectorise (docs/detector.md, "Speed"); with
// 8 floats a vector instead of 4 a frame's proposals take about a fifth less time.
//
// Both clones give the same bits: neither may use FMA (the list names avx2 alone), the
// build does not contract a * b + c (ISO C++ mode), and vectorised adds, multiplies,
// divisions, square roots and comparisons are exact IEEE operations in every width.
// tests/detect_test.cpp (Detector.EveryValueOf{A,AWorld2}FrameHasTheBaselineBuildsBits)
// holds the clones to the baseline build's bits on real frames of both worlds.
//
// Off under the sanitizers (their runtime starts after ifunc resolution) and where the
// attribute does not exist; AOS_NO_CLONES turns it off by hand.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_UNDEFINED__)
#define AOS_SANITIZED_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define AOS_SANITIZED_BUILD 1
#endif
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(AOS_NO_CLONES) && \
    !defined(AOS_SANITIZED_BUILD)
#define AOS_HOT_LOOPS __attribute__((target_clones("avx2", "default")))
#else
#define AOS_HOT_LOOPS
#endif

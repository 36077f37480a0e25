// Runtime dispatch by instruction set (compiler function multiversioning): a function marked
// ASPERITY_MULTIVERSION is compiled once per listed target and the loader picks the best one
// the CPU has (an ifunc, resolved once). So one binary runs on any x86-64 and still uses
// AVX2 / AVX-512 where they exist; nothing is baked in with -march=native. GCC only (Clang
// will not clone a member function declared before it is marked; the fuzz build uses Clang).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(ASPERITY_NO_MULTIVERSION)
#if __has_attribute(target_clones)
#define ASPERITY_MULTIVERSION __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
#endif
#ifndef ASPERITY_MULTIVERSION
#define ASPERITY_MULTIVERSION
#endif

#pragma once
// NS_FUZZ_CHECK: aborts (a finding) when an invariant the code promises does not hold. Standard
// library only, so that a target linking one library alone (fuzz_igtl) can use it.
#include <cstdio>
#include <cstdlib>

#define NS_FUZZ_CHECK(cond)                                                                                            \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__);                        \
            std::abort();                                                                                              \
        }                                                                                                              \
    } while (0)

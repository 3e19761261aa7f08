# Reliability (issue #7): the malformed-input corpus of tests/data/malformed, output safety,
# resource limits and numeric guards, all through the vct binary; docs/RELIABILITY.md.
vct_test(reliability_tests cli malformed_test.cpp output_safety_test.cpp resource_limits_test.cpp
         numeric_guard_test.cpp)
# Debian's assimp-testmodels through the loaders (skips itself when the package is absent).
vct_test(assimp_corpus_tests corpus assimp_corpus_test.cpp)

// Contract checks: a violated CHECK is a bug in vct (never bad user input), so it prints the values
// involved and aborts. Bad input is reported through vct::Result instead (see result.h).
#pragma once

#include <fmt/format.h>

namespace vct::detail {
[[noreturn]] void checkFailed(const char* file, int line, const char* expr, const std::string& values);
}  // namespace vct::detail

#define VCT_CHECK(cond)                                                \
    do {                                                               \
        if (!(cond)) [[unlikely]]                                      \
            ::vct::detail::checkFailed(__FILE__, __LINE__, #cond, {}); \
    } while (0)

#define VCT_CHECK_OP_(a, b, op)                                                \
    do {                                                                       \
        const auto& vctA_ = (a);                                               \
        const auto& vctB_ = (b);                                               \
        if (!(vctA_ op vctB_)) [[unlikely]]                                    \
            ::vct::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b,  \
                                       fmt::format("{} vs {}", vctA_, vctB_)); \
    } while (0)

#define VCT_CHECK_EQ(a, b) VCT_CHECK_OP_(a, b, ==)
#define VCT_CHECK_NE(a, b) VCT_CHECK_OP_(a, b, !=)
#define VCT_CHECK_LT(a, b) VCT_CHECK_OP_(a, b, <)
#define VCT_CHECK_LE(a, b) VCT_CHECK_OP_(a, b, <=)
#define VCT_CHECK_GT(a, b) VCT_CHECK_OP_(a, b, >)
#define VCT_CHECK_GE(a, b) VCT_CHECK_OP_(a, b, >=)

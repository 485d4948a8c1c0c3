// Names of the fit's enums (core/enum_names.hpp: one way for every module).
#include "selfcharge/core/enum_names.hpp"
#include "selfcharge/fit/varpro.hpp"

namespace selfcharge::fit {

namespace {
constexpr EnumName<Loss> kLossNames[] = {
    {Loss::kSquared, "squared"}, {Loss::kHuber, "huber"}, {Loss::kCauchy, "cauchy"}};
}  // namespace

Loss loss_from_string(std::string_view name) { return enum_from_name(kLossNames, name, "loss"); }

}  // namespace selfcharge::fit

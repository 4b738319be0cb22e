// Semantic labels of map polygons and ground-truth surfaces (JFR 2009 section 5.4). The
// numbers match flatland.v1.Label on the wire.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "core/image.h"

namespace flatland {

enum class Label : uint8_t {
  kNone = 0,  // no surface (sky, invalid pixel)
  kGround = 1,
  kLevel = 2,
  kVertical = 3,
  kStairs = 4,
  kUnknown = 5,
  kRamp = 6,
};
inline constexpr int kLabelCount = 7;

constexpr std::string_view labelName(Label label) {
  switch (label) {
    case Label::kNone:
      return "none";
    case Label::kGround:
      return "ground";
    case Label::kLevel:
      return "level";
    case Label::kVertical:
      return "vertical";
    case Label::kStairs:
      return "stairs";
    case Label::kUnknown:
      return "unknown";
    case Label::kRamp:
      return "ramp";
  }
  return "none";
}

// The paper's label colours, as the map exports and viewers draw them.
constexpr Rgb8 labelColor(Label label) {
  switch (label) {
    case Label::kGround:
      return {40, 180, 60};
    case Label::kLevel:
      return {230, 210, 40};
    case Label::kVertical:
      return {210, 50, 40};
    case Label::kStairs:
      return {140, 60, 200};
    case Label::kRamp:
      return {40, 160, 220};
    default:
      return {150, 150, 150};
  }
}

constexpr std::optional<Label> parseLabel(std::string_view name) {
  for (int i = 0; i < kLabelCount; ++i) {
    if (labelName(static_cast<Label>(i)) == name) return static_cast<Label>(i);
  }
  return std::nullopt;
}

}  // namespace flatland

// Names and secrets that must not repeat between runs (a simulated robot's token, a relay's
// id): hex digits from the operating system's entropy, not from a seeded generator.
#pragma once

#include <string>

namespace flatland {

// `digits` random hex digits.
std::string randomHex(int digits);

}  // namespace flatland

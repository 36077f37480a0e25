// The POV-Ray exporter's table of primitive writers (pov_primitives.cpp).
#pragma once

#include <string>
#include <string_view>

#include "asperity/field/primitive.h"

namespace asperity {

class PovFunctionWriter;

// SDL evaluating the primitive at (x, y, z), its helpers declared through the writer.
using PovPrimitiveWriter = std::string (*)(const Primitive& primitive, PovFunctionWriter& writer);
// nullptr for a primitive without a POV-Ray form (it can still be exported sampled).
PovPrimitiveWriter pov_primitive_writer(std::string_view name);

}  // namespace asperity

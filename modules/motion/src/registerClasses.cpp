#include "amm/motion/registerClasses.h"

#include <mrpt/core/initializer.h>
#include <mrpt/rtti/CObject.h>

#include "amm/motion/CActionVelocity.h"

namespace amm::motion
{
void registerClasses() { mrpt::rtti::registerClass(CLASS_ID(amm::CActionVelocity)); }
}  // namespace amm::motion

// Runs when the shared library is loaded, so stock tools that load it with
// `rawlog-edit -p libamm_motion.so` know the classes too.
MRPT_INITIALIZER(amm_motion_register) { amm::motion::registerClasses(); }

#include "amm/motion/CActionVelocity.h"

#include <mrpt/serialization/CArchive.h>

#include <ostream>

using namespace amm;

IMPLEMENTS_SERIALIZABLE(CActionVelocity, mrpt::obs::CAction, amm)

uint8_t CActionVelocity::serializeGetVersion() const { return 1; }

void CActionVelocity::serializeTo(mrpt::serialization::CArchive& out) const
{
    out << timestamp << v << w << dt;
}

void CActionVelocity::serializeFrom(mrpt::serialization::CArchive& in, uint8_t version)
{
    switch (version)
    {
        case 1:
            in >> timestamp >> v >> w >> dt;
            break;
        default:
            MRPT_THROW_UNKNOWN_SERIALIZATION_VERSION(version);
    }
}

void CActionVelocity::getDescriptionAsText(std::ostream& o) const
{
    CAction::getDescriptionAsText(o);
    o << "Velocity command: v = " << v << " m/s, w = " << w << " rad/s, dt = " << dt << " s\n";
}

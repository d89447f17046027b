#include "amm/motion/CActionVelocity.h"

#include <gtest/gtest.h>
#include <mrpt/io/CFileInputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/serialization/CArchive.h>

#include <cstdlib>

#include "amm/motion/registerClasses.h"

namespace
{
const std::string kGolden = std::string(AMM_SOURCE_DIR) + "/modules/motion/tests/golden/CActionVelocity_v1.bin";

amm::CActionVelocity goldenObject()
{
    amm::CActionVelocity a(3.0, 0.1, 1.0);
    a.timestamp = mrpt::Clock::fromDouble(1700000000.25);
    return a;
}
}  // namespace

TEST(CActionVelocity, RoundTrip)
{
    amm::motion::registerClasses();
    amm::CActionVelocity a(1.5, -0.25, 0.2);
    a.timestamp = mrpt::Clock::fromDouble(1234.5);
    mrpt::io::CMemoryStream buf;
    auto ar = mrpt::serialization::archiveFrom(buf);
    ar << a;
    buf.Seek(0);
    auto obj = ar.ReadObject();
    auto b = std::dynamic_pointer_cast<amm::CActionVelocity>(obj);
    ASSERT_TRUE(b);
    EXPECT_EQ(b->v, 1.5);
    EXPECT_EQ(b->w, -0.25);
    EXPECT_EQ(b->dt, 0.2);
    EXPECT_EQ(b->timestamp, a.timestamp);
}

TEST(CActionVelocity, ReadsGoldenVersion1)
{
    amm::motion::registerClasses();
    if (std::getenv("AMM_WRITE_GOLDEN"))
    {
        mrpt::io::CFileOutputStream f(kGolden);
        auto ar = mrpt::serialization::archiveFrom(f);
        ar << goldenObject();
    }
    mrpt::io::CFileInputStream f;
    ASSERT_TRUE(f.open(kGolden)) << kGolden;
    auto ar = mrpt::serialization::archiveFrom(f);
    auto b = std::dynamic_pointer_cast<amm::CActionVelocity>(ar.ReadObject());
    ASSERT_TRUE(b);
    const auto g = goldenObject();
    EXPECT_EQ(b->v, g.v);
    EXPECT_EQ(b->w, g.w);
    EXPECT_EQ(b->dt, g.dt);
    EXPECT_EQ(b->timestamp, g.timestamp);
}

TEST(CActionVelocity, DescriptionNamesTheCommand)
{
    const std::string s = amm::CActionVelocity(3.0, 0.1, 1.0).getDescriptionAsTextValue();
    EXPECT_NE(s.find("v = 3 m/s"), std::string::npos) << s;
}

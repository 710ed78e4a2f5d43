"""Robots that exist only in software, on a pseudo-terminal: the project's ASCII protocol and the
DYNAMIXEL, FEETECH and Hiwonder servo buses, each servo's control table kept as the makers
document it.  For tests, benchmarks and trying the editor without hardware."""

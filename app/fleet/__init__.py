"""Fleet backends: the protocol the emulator and MAVSDK share, and their implementations."""

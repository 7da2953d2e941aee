//! iceoryx2 message types and service names shared by all three binaries (stub).

//! iceoryx2 sample publisher (stub).

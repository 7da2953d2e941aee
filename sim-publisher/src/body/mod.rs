//! NACA 00xx lumped-vortex panel body (stub).

//! Distances and penetration depths against convex polytopes. Written by a helper.

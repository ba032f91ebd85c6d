//! Mission figures. Written by a helper.

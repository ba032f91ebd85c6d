//! The potential-field planner (paper section 3, Table 2). Written by a helper.

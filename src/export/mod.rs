//! Files made from a report for other tools and readers: the one-page HTML report.

pub mod html;

//! Printing to the terminal that survives a closed reader.
//!
//! `print!` and `eprint!` panic when the stream is gone (`vehsim run ... | head` closes the
//! pipe after ten lines). What vehsim prints is a report of files it writes anyway, so once a
//! stream is closed the rest of the text is dropped and the command goes on to write its
//! results and clean up its temporary folders.

/// `print!` that drops the text when standard output is closed.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

/// `println!` that drops the line when standard output is closed.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `eprintln!` that drops the line when standard error is closed.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

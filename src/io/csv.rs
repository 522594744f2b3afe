//! CSV tables written row by row (`history.csv`, `trajectory.csv`), with
//! numbers that read back to the same bits, and a resume that keeps the rows
//! up to the checkpoint and drops the ones written after it; and the same
//! tables read back whole, for the summaries built from them.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// `x` in the shortest form that parses back to the same f64; exponent form
/// for very small or large magnitudes so that no column grows huge.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An open CSV table.
#[derive(Debug)]
pub struct CsvTable {
    path: PathBuf,
    out: BufWriter<File>,
}

impl CsvTable {
    /// Creates (or truncates) `path` and writes the header.
    pub fn create(path: &Path, columns: &[String]) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{}", columns.join(","))?;
        Ok(CsvTable {
            path: path.to_path_buf(),
            out,
        })
    }

    /// Reopens `path` to continue after step `step`: rows of later steps (written
    /// after the checkpoint being resumed) are cut off. A missing file starts
    /// afresh; a file with other columns is an error, not overwritten.
    pub fn resume(path: &Path, columns: &[String], step: u64) -> std::io::Result<Self> {
        let header = columns.join(",");
        let Ok(file) = File::open(path) else {
            return Self::create(path, columns);
        };
        let mut reader = BufReader::new(file);
        let mut line = String::new();
        reader.read_line(&mut line)?;
        if line.trim_end() != header {
            return Err(std::io::Error::other(format!(
                "{} has other columns than this scene writes; move it away or choose another --out",
                path.display()
            )));
        }
        let mut keep = line.len() as u64;
        loop {
            line.clear();
            if reader.read_line(&mut line)? == 0 || !line.ends_with('\n') {
                break;
            }
            match line.split(',').next().and_then(|s| s.parse::<u64>().ok()) {
                Some(s) if s <= step => keep += line.len() as u64,
                _ => break,
            }
        }
        let mut file = OpenOptions::new().write(true).open(path)?;
        file.set_len(keep)?;
        file.seek(SeekFrom::End(0))?;
        Ok(CsvTable {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        })
    }

    /// Appends one row (without its newline).
    pub fn row(&mut self, row: &str) -> std::io::Result<()> {
        writeln!(self.out, "{row}")
    }

    /// Pushes buffered rows to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Where it is written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A CSV table read back whole, for the summaries that read a run's
/// `history.csv` (sweep outcomes, the shape study's insertion curve).
#[derive(Debug)]
pub struct ReadTable {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl ReadTable {
    /// Reads `path`; an unreadable file is an error naming it.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let split = |line: &str| line.split(',').map(str::to_string).collect::<Vec<_>>();
        let header = split(lines.next().unwrap_or_default());
        Ok(ReadTable {
            path: path.to_path_buf(),
            header,
            rows: lines.map(split).collect(),
        })
    }

    /// Index of column `name`; its absence is an error naming the file.
    pub fn column(&self, name: &str) -> Result<usize, String> {
        self.header
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| format!("{}: no column {name}", self.path.display()))
    }

    /// Indices of the columns whose names `keep` accepts.
    pub fn columns_where(&self, keep: impl Fn(&str) -> bool) -> Vec<usize> {
        (0..self.header.len())
            .filter(|&c| keep(&self.header[c]))
            .collect()
    }

    /// How many rows it has below the header.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether it has no rows below the header.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The value in `row`, `column`: `None` where it is empty (a tine not yet
    /// in), missing or not a number.
    pub fn number(&self, row: usize, column: usize) -> Option<f64> {
        self.rows[row]
            .get(column)
            .and_then(|v| v.parse::<f64>().ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1 + 0.2,
            1e-300,
            -3.5e-7,
            6.02e23,
            f64::MIN_POSITIVE,
        ] {
            let s = number(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(number(1e-20), "1e-20");
    }

    #[test]
    fn resume_cuts_rows_after_the_step() {
        let dir = std::env::temp_dir().join(format!("ballast-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("h.csv");
        let cols = vec!["step".to_string(), "x".to_string()];
        let mut t = CsvTable::create(&path, &cols).unwrap();
        for s in 0..5 {
            t.row(&format!("{s},{}", s * 10)).unwrap();
        }
        t.flush().unwrap();
        drop(t);
        let mut t = CsvTable::resume(&path, &cols, 2).unwrap();
        t.row("3,99").unwrap();
        t.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "step,x\n0,0\n1,10\n2,20\n3,99\n");
        let other = vec!["step".to_string()];
        assert!(CsvTable::resume(&path, &other, 2).is_err());
        let read = ReadTable::read(&path).unwrap();
        let x = read.column("x").unwrap();
        let xs: Vec<Option<f64>> = (0..read.len()).map(|r| read.number(r, x)).collect();
        assert_eq!(xs, [Some(0.0), Some(10.0), Some(20.0), Some(99.0)]);
        assert!(read.column("y").unwrap_err().contains("no column y"));
        assert_eq!(read.columns_where(|c| c != "step"), [1]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

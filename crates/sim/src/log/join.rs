//! The join: several files of one loop (each its own signals, its own clock) into one [`Log`]
//! on time.

use super::text::delimited;
use super::*;

impl Log {
    /// Reads a log a robot wrote as several text files, one per signal or group of signals,
    /// from one loop: each file `(name, text)` has a header and the same rows, with the same
    /// time column (the layout's `t`, else `t`) row for row; their columns are joined and read
    /// as one file in `layout`. A time column is kept once; any other name in two files is an
    /// error, as are files of different lengths or times.
    pub fn read_files<N: AsRef<str>, T: AsRef<str>>(
        files: &[(N, T)],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if files.len() == 1 {
            return Log::read(files[0].0.as_ref(), files[0].1.as_ref(), joints, layout);
        }
        let all: Vec<&str> = files.iter().map(|f| f.0.as_ref()).collect();
        let joined = all.join(" + ");
        let time = match &layout.time {
            None => "t".to_string(),
            Some(Time::Column(Columns::Names(n), _)) if n.len() == 1 => n[0].clone(),
            Some(_) => {
                return Err(LogError(format!(
                    "{joined}: several files are joined on a time column named in each (`t` or \
                     the layout's t=NAME), not on a rate or a column number"
                )))
            }
        };
        let mut header: Vec<String> = Vec::new();
        let mut rows: Vec<Vec<String>> = Vec::new();
        // The time of each row as the first file has it, and where.
        let mut times: Vec<(f64, usize)> = Vec::new();
        for (k, (name, text)) in files.iter().enumerate() {
            let (name, text) = (name.as_ref(), text.as_ref());
            let fail = |m: String| LogError(format!("{name}: {m}"));
            let (body, byte, _) = delimited(text, layout);
            let body = body.as_ref();
            let mut csv = csv::ReaderBuilder::new()
                .delimiter(byte)
                .trim(csv::Trim::All)
                .from_reader(body.as_bytes());
            let names: Vec<String> = csv
                .headers()
                .map_err(|e| fail(format!("cannot read the header: {e}")))?
                .iter()
                .map(String::from)
                .collect();
            let t_col = names.iter().position(|n| *n == time).ok_or_else(|| {
                fail(format!(
                    "no time column `{time}`: joined files each need it (its header: {})",
                    names.join(", ")
                ))
            })?;
            for (c, n) in names.iter().enumerate() {
                if c != t_col && header.contains(n) {
                    return Err(fail(format!(
                        "column `{n}` is also in an earlier file: joined files name each column once"
                    )));
                }
            }
            let lines: Vec<usize> = text
                .lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
                .map(|(i, _)| i + 1)
                .skip(1)
                .collect();
            let mut count = 0;
            for (r, record) in csv.records().enumerate() {
                let line = lines.get(r).copied().unwrap_or(r + 2);
                let record = record.map_err(|e| fail(format!("line {line}: {e}")))?;
                let t: f64 = record
                    .get(t_col)
                    .unwrap_or("")
                    .parse()
                    .map_err(|_| fail(format!("line {line}, column `{time}`: not a number")))?;
                if k == 0 {
                    times.push((t, line));
                    rows.push(record.iter().map(String::from).collect());
                } else {
                    let Some(&(t0, line0)) = times.get(r) else {
                        return Err(fail(format!(
                            "it has more rows than {} ({}): joined files have the same rows",
                            files[0].0.as_ref(),
                            times.len()
                        )));
                    };
                    if (t - t0).abs() > 1e-9 * t0.abs().max(1.0) {
                        return Err(fail(format!(
                            "line {line}: t = {t}, but {} has t = {t0} on its line {line0}: joined \
                             files have the same times row for row",
                            files[0].0.as_ref()
                        )));
                    }
                    rows[r].extend(
                        record
                            .iter()
                            .enumerate()
                            .filter(|(c, _)| *c != t_col)
                            .map(|(_, v)| v.to_string()),
                    );
                }
                count += 1;
            }
            if k > 0 && count != times.len() {
                return Err(fail(format!(
                    "it has {count} rows, {} has {}: joined files have the same rows",
                    files[0].0.as_ref(),
                    times.len()
                )));
            }
            header.extend(
                names
                    .into_iter()
                    .enumerate()
                    .filter(|(c, _)| k == 0 || *c != t_col)
                    .map(|(_, n)| n),
            );
        }
        // One comma-separated table (fields that hold a comma quoted), read as one file.
        let field = |f: &str| {
            if f.contains([',', '"']) {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.to_string()
            }
        };
        let mut text = header
            .iter()
            .map(|h| field(h))
            .collect::<Vec<_>>()
            .join(",");
        text.push('\n');
        for r in &rows {
            text.push_str(&r.iter().map(|v| field(v)).collect::<Vec<_>>().join(","));
            text.push('\n');
        }
        let merged = Layout {
            delimiter: Some(Delimiter::Byte(b',')),
            header: Header::Present,
            ..layout.clone()
        };
        let mut log = Log::read(&joined, &text, joints, &merged)?;
        // Rows are placed by the first file's lines.
        log.lines = times.iter().map(|t| t.1).collect();
        Ok(log)
    }
}

//! A streaming tokenizer for the `.pomdp` format: it reads bytes from a
//! [`BufRead`] one at a time and hands out one token of lookahead, so memory
//! does not grow with the file.

use std::fmt;
use std::io::BufRead;

use crate::ModelError;

/// The longest name or number accepted, in bytes: longer tokens are an
/// error, so a token's text never grows with the file.
pub(crate) const MAX_TOKEN_BYTES: usize = 1 << 16;

/// A reserved word of the format (case-sensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Keyword {
    Discount,
    Values,
    States,
    Actions,
    Observations,
    T,
    O,
    R,
    Uniform,
    Identity,
    Reward,
    Cost,
    Start,
    Include,
    Exclude,
    Reset,
}

impl Keyword {
    const ALL: [(&'static str, Keyword); 16] = [
        ("discount", Keyword::Discount),
        ("values", Keyword::Values),
        ("states", Keyword::States),
        ("actions", Keyword::Actions),
        ("observations", Keyword::Observations),
        ("T", Keyword::T),
        ("O", Keyword::O),
        ("R", Keyword::R),
        ("uniform", Keyword::Uniform),
        ("identity", Keyword::Identity),
        ("reward", Keyword::Reward),
        ("cost", Keyword::Cost),
        ("start", Keyword::Start),
        ("include", Keyword::Include),
        ("exclude", Keyword::Exclude),
        ("reset", Keyword::Reset),
    ];

    fn from_word(word: &str) -> Option<Self> {
        Self::ALL.iter().find(|(w, _)| *w == word).map(|&(_, k)| k)
    }

    /// The word as written in a file.
    pub(crate) fn as_str(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map(|&(w, _)| w)
            .unwrap_or("?")
    }
}

/// Whether `word` is reserved (and so cannot be a state, action or observation name).
pub(crate) fn is_reserved(word: &str) -> bool {
    Keyword::from_word(word).is_some()
}

/// What a token is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Tok {
    Colon,
    Star,
    Plus,
    Minus,
    /// An unsigned integer literal: its value as an index (when it fits) and as a number.
    Int(Option<usize>, f64),
    /// An unsigned floating-point literal.
    Float(f64),
    Keyword(Keyword),
    Name(String),
    Eof,
}

impl Tok {
    /// Whether the token is an unsigned number.
    pub(crate) fn is_number(&self) -> bool {
        matches!(self, Tok::Int(..) | Tok::Float(_))
    }
}

impl fmt::Display for Tok {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tok::Colon => f.write_str("':'"),
            Tok::Star => f.write_str("'*'"),
            Tok::Plus => f.write_str("'+'"),
            Tok::Minus => f.write_str("'-'"),
            Tok::Int(_, v) | Tok::Float(v) => write!(f, "the number {v}"),
            Tok::Keyword(k) => write!(f, "the keyword '{}'", k.as_str()),
            Tok::Name(n) => write!(f, "the name '{n}'"),
            Tok::Eof => f.write_str("the end of the file"),
        }
    }
}

/// A token and where it starts (1-based line and column).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Token {
    pub(crate) tok: Tok,
    pub(crate) line: usize,
    pub(crate) column: usize,
}

/// The tokenizer.
pub(crate) struct Lexer<R: BufRead> {
    reader: R,
    file: String,
    line: usize,
    column: usize,
    peeked: Option<Token>,
    text: String,
}

impl<R: BufRead> Lexer<R> {
    /// A tokenizer over `reader`; `file` names it in errors.
    pub(crate) fn new(reader: R, file: &str) -> Self {
        Self {
            reader,
            file: file.to_owned(),
            line: 1,
            column: 1,
            peeked: None,
            text: String::new(),
        }
    }

    /// A parse error at `(line, column)`.
    pub(crate) fn error_at(&self, line: usize, column: usize, message: String) -> ModelError {
        ModelError::Parse {
            file: self.file.clone(),
            line,
            column,
            message,
        }
    }

    /// The next token, without consuming it.
    pub(crate) fn peek(&mut self) -> Result<&Token, ModelError> {
        if self.peeked.is_none() {
            let token = self.scan()?;
            self.peeked = Some(token);
        }
        Ok(self.peeked.as_ref().expect("just filled"))
    }

    /// Consumes and returns the next token.
    pub(crate) fn next_token(&mut self) -> Result<Token, ModelError> {
        match self.peeked.take() {
            Some(t) => Ok(t),
            None => self.scan(),
        }
    }

    fn io_error(&self, source: std::io::Error) -> ModelError {
        ModelError::Io {
            path: self.file.clone(),
            source,
        }
    }

    fn peek_byte(&mut self) -> Result<Option<u8>, ModelError> {
        loop {
            match self.reader.fill_buf() {
                Ok(buf) => return Ok(buf.first().copied()),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(self.io_error(e)),
            }
        }
    }

    fn bump(&mut self, byte: u8) {
        self.reader.consume(1);
        if byte == b'\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
    }

    /// Skips whitespace and comments, then reads one token.
    fn scan(&mut self) -> Result<Token, ModelError> {
        loop {
            self.consume_while(|b| matches!(b, b' ' | b'\t' | b'\r' | b'\n'), false)?;
            if self.peek_byte()? != Some(b'#') {
                break;
            }
            self.consume_while(|b| b != b'\n', false)?;
        }
        let (line, column) = (self.line, self.column);
        let Some(b) = self.peek_byte()? else {
            return Ok(Token {
                tok: Tok::Eof,
                line,
                column,
            });
        };
        let tok = match b {
            b':' | b'*' | b'+' | b'-' => {
                self.bump(b);
                match b {
                    b':' => Tok::Colon,
                    b'*' => Tok::Star,
                    b'+' => Tok::Plus,
                    _ => Tok::Minus,
                }
            }
            b'0'..=b'9' | b'.' => self.number(line, column)?,
            b if b.is_ascii_alphabetic() => {
                self.text.clear();
                self.consume_while(
                    |b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-',
                    true,
                )?;
                match Keyword::from_word(&self.text) {
                    Some(k) => Tok::Keyword(k),
                    None => Tok::Name(self.text.clone()),
                }
            }
            other => {
                let shown = if other.is_ascii_graphic() {
                    format!("'{}'", other as char)
                } else {
                    format!("byte 0x{other:02x}")
                };
                return Err(self.error_at(
                    line,
                    column,
                    format!(
                        "unexpected character {shown}: expected a number, a name, ':', '*', '+', '-' or '#'"
                    ),
                ));
            }
        };
        Ok(Token { tok, line, column })
    }

    /// Reads a number: digits, an optional fraction, an optional exponent.
    fn number(&mut self, line: usize, column: usize) -> Result<Tok, ModelError> {
        self.text.clear();
        let mut is_int = true;
        self.digits()?;
        if self.peek_byte()? == Some(b'.') {
            is_int = false;
            self.take(b'.');
            self.digits()?;
        }
        if let Some(e @ (b'e' | b'E')) = self.peek_byte()? {
            is_int = false;
            self.take(e);
            if let Some(sign @ (b'+' | b'-')) = self.peek_byte()? {
                self.take(sign);
            }
            if !self.digits()? {
                return Err(self.malformed(line, column));
            }
        }
        if let Some(b) = self.peek_byte()?
            && (b.is_ascii_alphanumeric() || b == b'_' || b == b'.')
        {
            return Err(self.malformed(line, column));
        }
        if self.text == "." {
            return Err(self.malformed(line, column));
        }
        let value: f64 = self
            .text
            .parse()
            .map_err(|_| self.malformed(line, column))?;
        if !value.is_finite() {
            return Err(self.error_at(
                line,
                column,
                format!("the number '{}' is too large for a 64-bit float", self.text),
            ));
        }
        Ok(if is_int {
            Tok::Int(self.text.parse().ok(), value)
        } else {
            Tok::Float(value)
        })
    }

    fn take(&mut self, b: u8) {
        self.text.push(b as char);
        self.bump(b);
    }

    /// Reads a run of digits; whether there was at least one.
    fn digits(&mut self) -> Result<bool, ModelError> {
        Ok(self.consume_while(|b| b.is_ascii_digit(), true)? > 0)
    }

    /// Consumes the bytes for which `pred` holds (it must hold only for
    /// ASCII bytes), a buffer at a time, appending them to the token text
    /// when `keep`. Returns how many were consumed.
    fn consume_while(
        &mut self,
        pred: impl Fn(u8) -> bool,
        keep: bool,
    ) -> Result<usize, ModelError> {
        let mut total = 0;
        loop {
            let buf = match self.reader.fill_buf() {
                Ok(buf) => buf,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(self.io_error(e)),
            };
            let n = buf.iter().position(|&b| !pred(b)).unwrap_or(buf.len());
            let chunk = &buf[..n];
            match chunk.iter().rposition(|&b| b == b'\n') {
                Some(last) => {
                    self.line += chunk.iter().filter(|&&b| b == b'\n').count();
                    self.column = n - last;
                }
                None => self.column += n,
            }
            if keep {
                if self.text.len() + chunk.len() > MAX_TOKEN_BYTES {
                    return Err(self.error_at(
                        self.line,
                        self.column,
                        format!(
                            "a name or number longer than {MAX_TOKEN_BYTES} bytes: tokens must be shorter"
                        ),
                    ));
                }
                self.text.extend(chunk.iter().map(|&b| b as char));
            }
            let exhausted = n == buf.len() && n > 0;
            self.reader.consume(n);
            total += n;
            if !exhausted {
                return Ok(total);
            }
        }
    }

    /// The error for a malformed number, showing what was read so far and the next character.
    fn malformed(&mut self, line: usize, column: usize) -> ModelError {
        let mut shown = self.text.clone();
        if let Ok(Some(b)) = self.peek_byte()
            && b.is_ascii_graphic()
        {
            shown.push(b as char);
        }
        self.error_at(
            line,
            column,
            format!("malformed number '{shown}': expected digits with an optional fraction and exponent, like 0.25 or 1e-3"),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(text: &str) -> Result<Vec<Tok>, ModelError> {
        let mut lex = Lexer::new(text.as_bytes(), "<test>");
        let mut out = Vec::new();
        loop {
            let t = lex.next_token()?;
            if t.tok == Tok::Eof {
                return Ok(out);
            }
            out.push(t.tok);
        }
    }

    #[test]
    fn numbers_in_every_float_syntax() {
        let toks = tokens("1 0.5 5. 1e-3 2.5E+2 .25 007").unwrap();
        let values: Vec<f64> = toks
            .iter()
            .map(|t| match t {
                Tok::Int(_, v) | Tok::Float(v) => *v,
                other => panic!("not a number: {other:?}"),
            })
            .collect();
        assert_eq!(values, vec![1.0, 0.5, 5.0, 1e-3, 250.0, 0.25, 7.0]);
        assert_eq!(toks[0], Tok::Int(Some(1), 1.0));
        assert_eq!(toks[6], Tok::Int(Some(7), 7.0));
    }

    #[test]
    fn names_keywords_punctuation_and_comments() {
        let toks = tokens("T: tiger-left : * # a comment\n-1 +2 open_door reset").unwrap();
        assert_eq!(
            toks,
            vec![
                Tok::Keyword(Keyword::T),
                Tok::Colon,
                Tok::Name("tiger-left".into()),
                Tok::Colon,
                Tok::Star,
                Tok::Minus,
                Tok::Int(Some(1), 1.0),
                Tok::Plus,
                Tok::Int(Some(2), 2.0),
                Tok::Name("open_door".into()),
                Tok::Keyword(Keyword::Reset),
            ]
        );
    }

    #[test]
    fn positions_are_one_based_lines_and_columns() {
        let mut lex = Lexer::new("a\n  # c\n   bc".as_bytes(), "f");
        let a = lex.next_token().unwrap();
        let bc = lex.next_token().unwrap();
        assert_eq!((a.line, a.column), (1, 1));
        assert_eq!((bc.line, bc.column), (3, 4));
    }

    #[test]
    fn malformed_numbers_and_characters_are_errors_with_position() {
        for (text, col) in [
            ("T 1x", 3),
            ("  1e+", 3),
            ("0.5.5", 1),
            ("a ; b", 3),
            ("1e999", 1),
        ] {
            match tokens(text) {
                Err(ModelError::Parse { line, column, .. }) => {
                    assert_eq!((line, column), (1, col), "{text}");
                }
                other => panic!("{text}: expected a parse error, got {other:?}"),
            }
        }
    }
}

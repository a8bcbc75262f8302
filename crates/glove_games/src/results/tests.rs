use super::*;

fn row(participant: &str, level: &str, trial: u32) -> TrialResult {
    TrialResult {
        level: level.into(),
        ..example_row(participant, "glove", trial)
    }
}

fn file(rows: &[TrialResult]) -> String {
    let mut text = file_start();
    for r in rows {
        text.push_str(&row_line(r).unwrap());
    }
    text
}

fn parse(text: &str) -> Result<ResultsFile, ResultsError> {
    parse_results(text, Path::new("r.csv"))
}

#[test]
fn names_with_commas_quotes_and_line_breaks_round_trip_exactly() {
    let odd = row("P1", "Maze, \"hard\" one\nsecond line", 1);
    let mut shot = row("P2", "maze", 2);
    shot.hit = Some(false);
    let text = file(&[odd.clone(), shot.clone()]);
    assert!(text.starts_with(FORMAT_LINE), "{text}");
    assert!(
        text.contains(",41.250,"),
        "times to the millisecond: {text}"
    );
    let back = parse(&text).unwrap();
    assert_eq!(back.rows, vec![odd, shot]);
    assert_eq!(back.format, RESULTS_FORMAT);
    assert!(back.incomplete.is_none());
}

#[test]
fn format_1_files_still_read_and_a_later_format_is_refused() {
    let old = format!(
        "{RESULTS_HEADER}\np1,glove,1,glove-bot,maze,maze.ron,1,61.5,3,true,0,0,,false,3690\n\
         p1,keyboard,2,keyboard-bot,zigzag,zigzag.ron,2,48.25,1,true,0,0,true,false,2895\n"
    );
    let back = parse(&old).unwrap();
    assert_eq!(back.format, 1);
    assert_eq!(back.rows.len(), 2);
    assert_eq!(back.rows[0].time_s, 61.5);
    assert_eq!(back.rows[1].hit, Some(true));
    let later = format!("# glove-games results, format 3\n{RESULTS_HEADER}\n");
    let e = parse(&later).unwrap_err().to_string();
    assert!(
        e.contains("r.csv:1") && e.contains("format 3") && e.contains("another version"),
        "{e}"
    );
    let e = parse("a,b\n1,2\n").unwrap_err().to_string();
    assert!(e.contains("not a glove-games results file"), "{e}");
}

#[test]
fn columns_are_found_by_name_and_a_missing_one_is_named() {
    // Reordered, with a column of another tool's.
    let text = format!(
        "{FORMAT_LINE}\nframes,trial,participant,condition,input,game,level,seed,time_s,collisions,reached_goal,\
         obstacles_cleared,obstacles_total,hit,timed_out,note\n\
         2475,1,P1,glove,glove-bot,maze,maze,3,41.250,2,true,0,0,,false,\"a note, with a comma\"\n"
    );
    let back = parse(&text).unwrap();
    assert_eq!(back.rows, vec![row("P1", "maze", 1)]);
    let text = format!("{FORMAT_LINE}\nparticipant,condition,trial\nP1,glove,1\n");
    let e = parse(&text).unwrap_err().to_string();
    assert!(
        e.contains("r.csv:2") && e.contains("no `input` column"),
        "{e}"
    );
}

#[test]
fn a_torn_last_row_is_set_apart_even_where_it_would_parse() {
    let mut text = file(&[row("P1", "maze", 1), row("P1", "maze", 2)]);
    // The kill came in the middle of the last number: "2475" became "24".
    text.truncate(text.len() - 3);
    let back = parse(&text).unwrap();
    assert_eq!(back.rows, vec![row("P1", "maze", 1)]);
    assert!(back.incomplete.as_deref().unwrap().ends_with(",24"));
}

#[test]
fn a_bad_cell_names_its_line_and_column() {
    let text = file(&[row("P1", "maze", 1), row("P1", "maze", 2)]).replacen("41.250", "fast", 2);
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("r.csv:3") && e.contains("time_s"), "{e}");
    let text = file(&[row("P1", "maze", 1)]).replace(",true,", ",yes,");
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("r.csv:3") && e.contains("reached_goal"), "{e}");
    let text = format!("{}P1,glove\n", file(&[]));
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("r.csv:3") && e.contains("2 cells"), "{e}");
    let text = file(&[row("P1", "maze", 1)]).replace("41.250", "-1");
    assert!(
        parse(&text)
            .unwrap_err()
            .to_string()
            .contains("not a duration")
    );
}

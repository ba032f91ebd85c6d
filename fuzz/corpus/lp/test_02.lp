,
        ),
    ];
    for (text, token, what) in cases {
        let e = read_lp(text).expect_err(text);
        assert_eq!(&text[e.span.start..e.span.end], *token, 
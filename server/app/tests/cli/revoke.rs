//! Revoking a token, through the console (`DELETE /tokens/{name}`) or with `feedtrack
//! token revoke` from another process: refused on REST from the next request, though the
//! console authenticates from memory, and its open stream is closed with code 4001.

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;

use crate::common::{Server, client_with, token_add};

type Stream =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn open_stream(server: &Server, token: &str) -> Stream {
    let url = server.url("stream").replacen("http://", "ws://", 1);
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("{url}?access_token={token}"))
        .await
        .expect("the stream opens");
    let hello = ws.next().await.unwrap().unwrap();
    assert!(hello.to_text().unwrap().contains("\"hello\""), "{hello:?}");
    ws
}

/// Reads until the close frame, at most `messages` messages (snapshots come 30 a
/// second); its code and reason.
async fn close_of(ws: &mut Stream, messages: usize) -> (u16, String) {
    for _ in 0..messages {
        // A guard against a hang only: the bound is the count of messages.
        let m = tokio::time::timeout(std::time::Duration::from_secs(10), ws.next())
            .await
            .expect("the stream still sends or closes");
        match m {
            Some(Ok(Message::Close(Some(frame)))) => {
                return (frame.code.into(), frame.reason.to_string());
            }
            Some(Ok(Message::Close(None))) | None => panic!("closed without a code"),
            Some(Ok(_)) => {}
            Some(Err(e)) => panic!("the stream failed: {e}"),
        }
    }
    panic!("the stream is still open after {messages} messages");
}

async fn status_code(server: &Server, token: &str) -> u16 {
    client_with(Some(token))
        .get(server.url("status"))
        .send()
        .await
        .unwrap()
        .status()
        .as_u16()
}

#[tokio::test]
async fn a_revoked_token_is_refused_at_once_and_its_open_stream_is_closed() {
    let server = Server::start(&[]);
    let by_console = token_add(&server.db, "viewer", "display-1");
    let by_cli = token_add(&server.db, "viewer", "display-2");
    let mut stream_1 = open_stream(&server, &by_console).await;
    let mut stream_2 = open_stream(&server, &by_cli).await;
    assert_eq!(status_code(&server, &by_console).await, 200);
    assert_eq!(status_code(&server, &by_cli).await, 200);

    // Through the console: done before it answers.
    let admin = server.client();
    let answer = admin
        .delete(server.url("tokens/display-1"))
        .send()
        .await
        .unwrap();
    assert_eq!(answer.status().as_u16(), 200);
    assert_eq!(status_code(&server, &by_console).await, 401);
    let estop = client_with(Some(&by_console))
        .post(server.url("estop"))
        .send()
        .await
        .unwrap();
    assert_eq!(
        estop.status().as_u16(),
        401,
        "a revoked token E-stops nothing"
    );
    let (code, reason) = close_of(&mut stream_1, 100).await;
    assert_eq!(code, 4001, "{reason}");
    assert!(reason.contains("revoked"), "{reason}");
    // The other token's stream and requests go on.
    assert_eq!(status_code(&server, &by_cli).await, 200);
    let again = admin
        .delete(server.url("tokens/display-1"))
        .send()
        .await
        .unwrap();
    assert_eq!(again.status().as_u16(), 404);

    // From another process: done by the time the command returns.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(["token", "revoke", "display-2", "--db"])
        .arg(&server.db)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert_eq!(status_code(&server, &by_cli).await, 401);
    let (code, reason) = close_of(&mut stream_2, 100).await;
    assert_eq!(code, 4001, "{reason}");
    // The admin is untouched.
    assert_eq!(
        admin
            .get(server.url("status"))
            .send()
            .await
            .unwrap()
            .status()
            .as_u16(),
        200
    );
}

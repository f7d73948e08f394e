"""dora monitor node: a passive subscriber to every reading and command."""

from dora import Node


def main() -> None:
    for event in Node():
        if event["type"] == "STOP":
            break


if __name__ == "__main__":
    main()

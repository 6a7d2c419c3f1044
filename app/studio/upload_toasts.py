"""Viser's own upload toast, taken back when the studio refuses the file.

The viser client shows "File uploaded successfully." (``UploadButton.tsx``) for every upload,
under the notification id ``"upload-" + transfer_uuid``, before the server has looked at the
file. For a refused file that toast contradicts the studio's "Upload refused", so the
studio records each upload's transfer id as it starts and hides that toast on refusal.
"""

from __future__ import annotations

import threading

import viser
from viser import _messages


class UploadToasts:
    """Remembers the last upload of each tab, to hide its toast.

    Parameters
    ----------
    server : viser.ViserServer
        Its websocket server gets one more handler for the start of an upload.
    """

    def __init__(self, server: viser.ViserServer):
        self._latest: dict[int, str] = {}
        self._lock = threading.Lock()
        server._websock_server.register_handler(_messages.FileTransferStartUpload,
                                                self._started)

    def _started(self, client_id: int, message: _messages.FileTransferStartUpload) -> None:
        with self._lock:
            self._latest[client_id] = message.transfer_uuid

    def dismiss(self, client: viser.ClientHandle | None) -> None:
        """Hide the success toast of ``client``'s last upload (no-op if none is known)."""
        if client is None:
            return
        with self._lock:
            transfer = self._latest.pop(client.client_id, None)
        if transfer is not None:
            client._websock_connection.queue_message(
                _messages.RemoveNotificationMessage(uuid=f"upload-{transfer}"))
